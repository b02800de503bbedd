//! The `event-counts` figure: events per agent as bars, this run beside the paper's
//! count (Tables 2 and 3) when the paper has one, with the rate (% of instants) on
//! the right-hand axis.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::axes;
use super::canvas::{self, de, Figure};
use super::legend::{self, Entry, Swatch};
use super::model::{Counts, Meta};
use super::style::{self, LABEL, NOTE, TICK};

pub struct CountsFigure<'a> {
    pub meta: &'a Meta,
    pub counts: &'a Counts,
}

impl CountsFigure<'_> {
    fn paper(&self, i: usize) -> Option<u32> {
        self.counts
            .paper
            .as_ref()
            .and_then(|p| p.get(i).copied().flatten())
    }

    fn has_paper(&self) -> bool {
        (0..self.meta.agents.len()).any(|i| self.paper(i).is_some())
    }
}

impl Figure for CountsFigure<'_> {
    fn stem(&self) -> &'static str {
        "event-counts"
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let title = format!("{}: events per agent", self.meta.title);
        let body = canvas::titled(root, &title)?;
        let agents = &self.meta.agents;
        let n = agents.len();
        let (band, area) = body.split_vertically(46);
        let paper = self.has_paper();
        let mut entries = vec![
            Entry::new(
                "this run, leaders",
                Swatch::Bar {
                    colour: style::LEADER_COLOUR,
                },
            ),
            Entry::new(
                "this run, followers",
                Swatch::Bar {
                    colour: style::FOLLOWER_COLOUR,
                },
            ),
        ];
        if paper {
            entries.push(Entry::new(
                self.counts.paper_label.as_str(),
                Swatch::Bar {
                    colour: style::PAPER,
                },
            ));
        }
        legend::flow(&band, &entries)?;
        if n == 0 {
            return canvas::note(&area, "no agents");
        }

        let run = |i: usize| self.counts.run.get(i).copied().unwrap_or(0);
        let max = (0..n)
            .map(|i| (run(i) as f64).max(f64::from(self.paper(i).unwrap_or(0))))
            .fold(0.0, f64::max);
        let y_range = axes::from_zero(max, 0.14);
        let x_range = -0.5..(n as f64 - 0.5);
        let steps = self.counts.steps;
        let rate_range = if steps > 0 {
            0.0..(y_range.end * 100.0 / steps as f64)
        } else {
            0.0..1.0
        };
        let id_label = |v: &f64| -> String {
            let r = v.round();
            if (v - r).abs() > 1e-6 || r < 0.0 || r >= n as f64 {
                String::new()
            } else {
                agents[r as usize].id.to_string()
            }
        };
        let mut chart = ChartBuilder::on(&area)
            .margin_left(10)
            .margin_right(10)
            .margin_top(10)
            .margin_bottom(8)
            .x_label_area_size(TICK + LABEL + 26)
            .y_label_area_size(TICK * 3 + LABEL + 10)
            .right_y_label_area_size(if steps > 0 { TICK * 3 + LABEL + 10 } else { 0 })
            .build_cartesian_2d(x_range.clone(), y_range.clone())
            .map_err(de)?
            .set_secondary_coord(x_range.clone(), rate_range);
        chart
            .configure_mesh()
            .label_style(style::text(TICK))
            .axis_desc_style(style::text(LABEL))
            .x_labels(n + 1)
            .x_label_formatter(&id_label)
            .y_labels(8)
            .y_label_formatter(&|v| style::tick(*v))
            .x_desc("agent")
            .y_desc("events (count)")
            .disable_x_mesh()
            .bold_line_style(style::GRID)
            .light_line_style(RGBColor(244, 244, 244))
            .draw()
            .map_err(de)?;
        if steps > 0 {
            chart
                .configure_secondary_axes()
                .label_style(style::text(TICK))
                .axis_desc_style(style::text(LABEL))
                .y_labels(8)
                .y_label_formatter(&|v| style::tick(*v))
                .y_desc("event rate (%)")
                .draw()
                .map_err(de)?;
        }

        let half = if paper { 0.39 } else { 0.3 };
        for (i, agent) in agents.iter().enumerate() {
            let x = i as f64;
            let colour = if agent.leader {
                style::LEADER_COLOUR
            } else {
                style::FOLLOWER_COLOUR
            };
            let (run_l, run_r) = if paper {
                (x - half, x - 0.02)
            } else {
                (x - half, x + half)
            };
            let v = run(i) as f64;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(run_l, 0.0), (run_r, v.min(y_range.end))],
                    colour.filled(),
                )))
                .map_err(de)?;
            value_label(chart.plotting_area(), (run_l + run_r) / 2.0, v, y_range.end)?;
            if let Some(p) = self.paper(i) {
                let (l, r) = (x + 0.02, x + half);
                let p = f64::from(p);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(l, 0.0), (r, p.min(y_range.end))],
                        style::PAPER.filled(),
                    )))
                    .map_err(de)?;
                value_label(chart.plotting_area(), (l + r) / 2.0, p, y_range.end)?;
            }
        }
        Ok(())
    }
}

/// Writes `v` above a bar at `x`.
fn value_label<DB: DrawingBackend, CT>(
    plot: &DrawingArea<DB, CT>,
    x: f64,
    v: f64,
    top: f64,
) -> Result<()>
where
    CT: CoordTranslate<From = (f64, f64)>,
{
    plot.draw(
        &(EmptyElement::at((x, v.min(top)))
            + Text::new(
                format!("{v:.0}"),
                (0, -4),
                style::anchored(style::text(NOTE), HPos::Center, VPos::Bottom),
            )),
    )
    .map_err(de)
}
