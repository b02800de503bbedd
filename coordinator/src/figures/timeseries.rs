//! Panels of per-agent curves over time, linear or log-scale, with one legend of the
//! agents beside them: the renderer of the `errors` and `adaptive` figures.

use std::ops::Range;

use anyhow::Result;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::axes;
use super::canvas::{self, de, Figure};
use super::legend::{self, Entry, Swatch};
use super::model::{Meta, Panel};
use super::style::{self, LABEL, PANEL_TITLE, TICK};

/// Width of the legend column on the right of the panels.
pub const LEGEND_W: u32 = 215;
/// Height of a panel's title band.
pub const PANEL_HEAD: u32 = 34;
/// Most points drawn per curve.
pub const MAX_POINTS: usize = 2000;

/// A figure of time-series panels laid out in a grid of `cols` columns.
pub struct TimeSeries<'a> {
    pub stem: &'static str,
    pub title: String,
    pub meta: &'a Meta,
    pub panels: Vec<Panel>,
    pub cols: usize,
}

impl Figure for TimeSeries<'_> {
    fn stem(&self) -> &'static str {
        self.stem
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let body = canvas::titled(root, &self.title)?;
        let (w, _) = body.dim_in_pixel();
        let (plots, side) = body.split_horizontally(w.saturating_sub(LEGEND_W));
        if self.panels.is_empty() {
            return canvas::note(&plots, "no data");
        }
        let cols = self.cols.clamp(1, self.panels.len());
        let rows = self.panels.len().div_ceil(cols);
        let cells = canvas::grid(&plots, rows, cols, LABEL + 6);
        // One y-label width for all panels, so that their plots line up.
        let mut widest = 0;
        for panel in &self.panels {
            widest = widest.max(tick_width(&plots, panel)?);
        }
        let y_area = widest + LABEL + 26;
        for (k, (panel, cell)) in self.panels.iter().zip(&cells).enumerate() {
            let bottom = k + cols >= self.panels.len();
            draw_panel(cell, panel, self.meta, bottom, y_area)?;
        }
        legend::column(
            &side.margin(PANEL_HEAD + 6, 0, 4, 4),
            Some("agent"),
            &self.legend(),
        )
    }
}

impl TimeSeries<'_> {
    fn legend(&self) -> Vec<Entry> {
        let mut shown: Vec<usize> = self
            .panels
            .iter()
            .flat_map(|p| p.curves.iter().map(|c| c.agent))
            .filter(|&a| a < self.meta.agents.len())
            .collect();
        shown.sort_unstable();
        shown.dedup();
        let mut entries: Vec<Entry> = shown
            .into_iter()
            .map(|a| {
                Entry::new(
                    self.meta.agents[a].compact(),
                    Swatch::Line {
                        colour: style::agent_colour(&self.meta.agents, a),
                        width: style::LINE + 1,
                        dashed: false,
                    },
                )
            })
            .collect();
        if !self.meta.switches.is_empty() {
            entries.push(Entry::new(
                "target switch",
                Swatch::Line {
                    colour: style::SWITCH,
                    width: 2,
                    dashed: true,
                },
            ));
        }
        entries
    }
}

/// Dashed vertical lines at a maneuver's target switches (times in `x`).
pub fn draw_switches<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    switches: &[f64],
    x: &Range<f64>,
    y: &Range<f64>,
) -> Result<()> {
    for &t in switches.iter().filter(|t| x.contains(t)) {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(t, y.start), (t, y.end)],
                8,
                6,
                style::SWITCH.stroke_width(2),
            ))
            .map_err(de)?;
    }
    Ok(())
}

/// The time axis of a run: [0, duration], or the data's span if the duration is odd.
pub fn time_range(meta: &Meta, data: impl IntoIterator<Item = f64>) -> Range<f64> {
    if meta.duration.is_finite() && meta.duration > 0.0 {
        0.0..meta.duration
    } else {
        axes::linear(axes::bounds(data), 0.0, (0.0, 1.0))
    }
}

/// Draws one panel in `cell`: its title, axes, the target switches and the curves.
/// The y range of a panel: decades (as exponents) on a log axis, padded bounds else.
fn y_range(panel: &Panel) -> Range<f64> {
    let values = panel
        .curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1));
    if panel.log {
        axes::decades(values, 14)
    } else {
        axes::linear(axes::bounds(values), 0.06, (0.0, 1.0))
    }
}

/// Width in pixels of the widest y tick label of a panel.
fn tick_width<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> Result<u32> {
    let r = y_range(panel);
    let mut widest = 0u32;
    for v in [r.start, r.end, (r.start + r.end) / 2.0] {
        let label = if panel.log {
            style::decade(v.round() as i32)
        } else {
            style::tick(v)
        };
        let (w, _) = area
            .estimate_text_size(&label, &style::text(TICK))
            .map_err(de)?;
        widest = widest.max(w);
    }
    Ok(widest)
}

fn draw_panel<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    panel: &Panel,
    meta: &Meta,
    bottom: bool,
    y_area: u32,
) -> Result<()> {
    let (head, area) = cell.split_vertically(PANEL_HEAD);
    let (hw, hh) = head.dim_in_pixel();
    head.draw_text(
        &panel.title,
        &style::anchored(style::bold(PANEL_TITLE), HPos::Center, VPos::Center),
        (hw as i32 / 2 + 40, hh as i32 / 2 + 2),
    )
    .map_err(de)?;

    let x_range = time_range(
        meta,
        panel
            .curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.0)),
    );
    let y_range = y_range(panel);
    let log = panel.log;
    let x_area = if bottom { TICK + LABEL + 24 } else { TICK + 18 };
    // No more tick labels than fit one above the other with some air; on a log
    // axis every decade keeps its grid line and every `every`-th its label.
    let (_, area_h) = area.dim_in_pixel();
    let plot_h = area_h.saturating_sub(x_area + 10);
    let fit = (plot_h / (TICK * 3 / 2)).max(2) as usize;
    let decades = (y_range.end - y_range.start).round().max(1.0) as usize;
    let every = decades.div_ceil(fit.saturating_sub(1).max(1)).max(1) as i64;
    let y_fmt = move |v: &f64| -> String {
        if log {
            let r = v.round();
            if (v - r).abs() < 1e-6 && (r as i64).rem_euclid(every) == 0 {
                style::decade(r as i32)
            } else {
                String::new()
            }
        } else {
            style::tick(*v)
        }
    };

    let mut chart = ChartBuilder::on(&area)
        .margin_left(6)
        .margin_right(18)
        .margin_top(4)
        .margin_bottom(6)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area)
        .build_cartesian_2d(x_range.clone(), y_range.clone())
        .map_err(de)?;
    let mut mesh = chart.configure_mesh();
    mesh.label_style(style::text(TICK))
        .axis_desc_style(style::text(LABEL))
        .x_labels(10)
        .x_label_formatter(&|v| style::tick(*v))
        .y_label_formatter(&y_fmt)
        .y_desc(panel.y_label.as_str())
        .bold_line_style(style::GRID)
        .light_line_style(RGBColor(244, 244, 244));
    if bottom {
        mesh.x_desc("time (s)");
    }
    if log {
        mesh.y_labels(decades + 1).y_max_light_lines(0);
    } else {
        mesh.y_labels(fit.min(6));
    }
    mesh.draw().map_err(de)?;

    draw_switches(&mut chart, &meta.switches, &x_range, &y_range)?;

    let mut drawn = 0usize;
    for curve in &panel.curves {
        let colour = style::agent_colour(&meta.agents, curve.agent);
        let pts: Vec<(f64, f64)> = curve
            .points
            .iter()
            .map(|&(t, v)| {
                let y = if log {
                    axes::log10(v).unwrap_or(f64::NAN)
                } else {
                    v
                };
                (
                    t,
                    if y.is_nan() {
                        y
                    } else {
                        axes::clamp(y, &y_range)
                    },
                )
            })
            .collect();
        for run in axes::runs(&axes::thin(&pts, MAX_POINTS)) {
            drawn += run.len();
            if run.len() == 1 {
                chart
                    .draw_series(std::iter::once(Circle::new(run[0], 2, colour.filled())))
                    .map_err(de)?;
                continue;
            }
            let px: Vec<(i32, i32)> = run.iter().map(|p| chart.backend_coord(p)).collect();
            for piece in axes::unkinked(&run, &px) {
                chart
                    .draw_series(LineSeries::new(piece, colour.stroke_width(style::LINE)))
                    .map_err(de)?;
            }
        }
    }
    if drawn == 0 {
        canvas::note(&chart.plotting_area().strip_coord_spec(), "no data")?;
    }
    Ok(())
}
