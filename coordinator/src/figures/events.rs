//! The `events` figure (the paper's Figs. 3 and 7): one row per agent, a tick at
//! every triggering instant, time in seconds across, the count at the end of a row.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::canvas::{self, de, Figure};
use super::model::{Events, Meta};
use super::style::{self, LABEL, TICK};
use super::timeseries::{draw_switches, time_range};

pub struct EventsFigure<'a> {
    pub meta: &'a Meta,
    pub events: &'a Events,
}

impl Figure for EventsFigure<'_> {
    fn stem(&self) -> &'static str {
        "events"
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let title = format!("{}: triggering instants", self.meta.title);
        let body = canvas::titled(root, &title)?;
        let agents = &self.meta.agents;
        let n = agents.len();
        if n == 0 {
            return canvas::note(&body, "no agents");
        }
        let x_range = time_range(self.meta, self.events.times.iter().flatten().copied());
        let y_range = -0.5..(n as f64 - 0.5);
        // Agent 1 on the top row.
        let row_y = |i: usize| (n - 1 - i) as f64;
        let label = |v: &f64| -> String {
            let r = v.round();
            if (v - r).abs() > 1e-6 || r < 0.0 || r >= n as f64 {
                return String::new();
            }
            let i = n - 1 - r as usize;
            agents[i].compact()
        };
        let mut widest = 0;
        for agent in agents {
            let (w, _) = body
                .estimate_text_size(&agent.compact(), &style::text(TICK))
                .map_err(de)?;
            widest = widest.max(w);
        }
        let count_w = body
            .estimate_text_size("events 0000", &style::text(TICK))
            .map_err(de)?
            .0;
        let mut chart = ChartBuilder::on(&body)
            .margin_left(10)
            .margin_right(14 + count_w)
            .margin_top(40)
            .margin_bottom(8)
            .x_label_area_size(TICK + LABEL + 26)
            .y_label_area_size(widest + LABEL + 30)
            .build_cartesian_2d(x_range.clone(), y_range.clone())
            .map_err(de)?;
        chart
            .configure_mesh()
            .label_style(style::text(TICK))
            .axis_desc_style(style::text(LABEL))
            .x_labels(12)
            .x_label_formatter(&|v| style::tick(*v))
            .y_labels(n + 1)
            .y_label_formatter(&label)
            .x_desc("time (s)")
            .y_desc("agent")
            .disable_y_mesh()
            .bold_line_style(style::GRID)
            .light_line_style(RGBColor(244, 244, 244))
            .draw()
            .map_err(de)?;

        // Row separators, leaders apart from followers by a darker line.
        for i in 1..n {
            let y = row_y(i) + 0.5;
            let c = if agents[i].leader != agents[i - 1].leader {
                RGBColor(120, 120, 120)
            } else {
                style::GRID
            };
            chart
                .draw_series(LineSeries::new(
                    vec![(x_range.start, y), (x_range.end, y)],
                    c.stroke_width(1),
                ))
                .map_err(de)?;
        }
        draw_switches(&mut chart, &self.meta.switches, &x_range, &y_range)?;

        let (_, plot_h) = chart.plotting_area().dim_in_pixel();
        let half = ((f64::from(plot_h) / n as f64) * 0.36).clamp(2.0, 40.0) as i32;
        for i in 0..n {
            let colour = style::agent_colour(agents, i);
            let y = row_y(i);
            let times = self.events.times.get(i).map(Vec::as_slice).unwrap_or(&[]);
            chart
                .draw_series(
                    times
                        .iter()
                        .filter(|t| (x_range.start..=x_range.end).contains(*t))
                        .map(|&t| {
                            EmptyElement::at((t, y))
                                + PathElement::new(
                                    vec![(0, -half), (0, half)],
                                    colour.stroke_width(2),
                                )
                        }),
                )
                .map_err(de)?;
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((x_range.end, y))
                        + Text::new(
                            format!("{}", times.len()),
                            (14, 0),
                            style::anchored(style::text(TICK), HPos::Left, VPos::Center),
                        ),
                ))
                .map_err(de)?;
        }
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((x_range.end, y_range.end))
                    + Text::new(
                        "events",
                        (14, -8),
                        style::anchored(style::bold(TICK), HPos::Left, VPos::Bottom),
                    ),
            ))
            .map_err(de)?;
        Ok(())
    }
}
