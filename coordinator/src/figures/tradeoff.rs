//! The `tradeoff` figure of `coordinator compare`: total events (log scale) against
//! the integrated formation error, one point per rule and seed, one colour and
//! marker per rule, so the communication a rule spends and the error it leaves are
//! seen at a glance.

use std::path::{Path, PathBuf};

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::axes;
use super::canvas::{self, de, Figure};
use super::legend::{self, Entry, Swatch};
use super::style::{self, Shape, LABEL, TICK};

/// One run of the comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct TradeoffPoint {
    pub rule: String,
    pub seed: u64,
    pub events: f64,
    pub error_integral: f64,
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(90, 90, 90),
];
const SHAPES: [Shape; 4] = [
    Shape::Circle,
    Shape::Square,
    Shape::Triangle,
    Shape::Diamond,
];

/// Colour, marker and fill of the `index`-th rule (hollow markers past the fourth).
fn look(index: usize) -> (RGBColor, Shape, bool) {
    (
        COLOURS[index % COLOURS.len()],
        SHAPES[index % SHAPES.len()],
        (index / SHAPES.len()).is_multiple_of(2),
    )
}

/// A log-axis label with two significant digits (the ticks plotters puts on a
/// short log range are not at round numbers, so none may be left blank).
fn two_digits(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let scale = 10f64.powf(v.log10().floor() - 1.0);
    let r = (v / scale).round() * scale;
    if r >= 10.0 {
        format!("{r:.0}")
    } else {
        format!("{r:.1}")
    }
}

struct TradeoffFigure<'a> {
    title: &'a str,
    rules: &'a [String],
    points: &'a [TradeoffPoint],
}

impl Figure for TradeoffFigure<'_> {
    fn stem(&self) -> &'static str {
        "tradeoff"
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let body = canvas::titled(root, self.title)?;
        let (band, area) = body.split_vertically(46);
        let entries: Vec<Entry> = self
            .rules
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let (colour, shape, filled) = look(i);
                Entry::new(
                    r.as_str(),
                    Swatch::Mark {
                        shape,
                        colour,
                        filled,
                    },
                )
            })
            .collect();
        legend::flow(&band, &entries)?;
        let shown: Vec<&TradeoffPoint> = self
            .points
            .iter()
            .filter(|p| p.events > 0.0 && p.error_integral.is_finite())
            .collect();
        if shown.is_empty() {
            return canvas::note(&area, "no data");
        }
        let (lo, hi) = axes::bounds(shown.iter().map(|p| p.events)).unwrap_or((1.0, 10.0));
        // Whole decades, so that the log axis always has labelled ticks (plotters
        // puts none inside a range shorter than a decade).
        let x =
            10f64.powf((lo / 1.5).max(0.5).log10().floor())..10f64.powf((hi * 1.5).log10().ceil());
        let y = axes::linear(
            axes::bounds(shown.iter().map(|p| p.error_integral)),
            0.08,
            (0.0, 1.0),
        );
        let mut chart = ChartBuilder::on(&area)
            .margin_left(10)
            .margin_right(30)
            .margin_top(10)
            .margin_bottom(8)
            .x_label_area_size(TICK + LABEL + 26)
            .y_label_area_size(TICK * 3 + LABEL + 10)
            .build_cartesian_2d(x.log_scale(), y.clone())
            .map_err(de)?;
        chart
            .configure_mesh()
            .label_style(style::text(TICK))
            .axis_desc_style(style::text(LABEL))
            .x_labels(8)
            .x_label_formatter(&|v| two_digits(*v))
            .y_labels(8)
            .y_label_formatter(&|v| style::tick(*v))
            .x_desc("events, all agents (log scale)")
            .y_desc("∫ max_i ‖p_i − p*_i‖ dt")
            .bold_line_style(style::GRID)
            .light_line_style(RGBColor(244, 244, 244))
            .draw()
            .map_err(de)?;
        let mut seeds: Vec<u64> = shown.iter().map(|p| p.seed).collect();
        seeds.sort_unstable();
        seeds.dedup();
        for seed in seeds {
            let mut line: Vec<(f64, f64)> = shown
                .iter()
                .filter(|p| p.seed == seed)
                .map(|p| (p.events, p.error_integral))
                .collect();
            line.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(std::iter::once(PathElement::new(
                    line,
                    RGBColor(200, 200, 200).stroke_width(1),
                )))
                .map_err(de)?;
        }
        let plot = chart.plotting_area();
        for (i, rule) in self.rules.iter().enumerate() {
            let (colour, shape, filled) = look(i);
            for p in shown.iter().filter(|p| &p.rule == rule) {
                plot.draw(&style::marker(
                    (p.events, p.error_integral),
                    shape,
                    7,
                    colour,
                    filled,
                ))
                .map_err(de)?;
            }
        }
        Ok(())
    }
}

/// Writes `dir/tradeoff.png` and `.svg`; `rules` orders the legend and colours.
pub fn write_tradeoff(
    dir: &Path,
    title: &str,
    rules: &[String],
    points: &[TradeoffPoint],
) -> Result<Vec<PathBuf>> {
    canvas::render(
        dir,
        &TradeoffFigure {
            title,
            rules,
            points,
        },
    )
}
