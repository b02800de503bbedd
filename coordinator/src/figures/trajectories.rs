//! The `trajectories` figure (the paper's Figs. 2 and 6): every agent's true
//! position over the run, from a circle at t = 0 to a triangle (leader) or square
//! (follower) at the end, over the nominal formation (grey, dashed) and the target
//! formation Γaᵢ + b of the final scenario (black) drawn with the graph's edges.
//! Three position components give three projections (x–y, x–z, y–z) on equal
//! scales; two give the plane. On the unicycle plant every path carries heading
//! marks: arrows along θᵢ at evenly spaced instants and at the end.

use anyhow::Result;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::axes;
use super::canvas::{self, de, Figure};
use super::legend::{self, Entry, Swatch};
use super::model::{Meta, Positions};
use super::style::{self, Shape, LABEL, PANEL_TITLE, TICK};

/// Most points drawn per trajectory.
const MAX_POINTS: usize = 1500;
/// Height of a projection's title band.
const PANEL_HEAD: u32 = 34;
/// Width of the legend column (plane figures).
const LEGEND_W: u32 = 300;
/// Heading marks per trajectory (besides the one at the end).
const HEADING_MARKS: usize = 10;
/// Length of a heading mark, as a fraction of the plot's span.
const HEADING_LEN: f64 = 0.04;

pub struct TrajectoriesFigure<'a> {
    pub meta: &'a Meta,
    pub positions: &'a Positions,
}

impl TrajectoriesFigure<'_> {
    fn dims(&self) -> usize {
        self.positions.axes.len()
    }

    /// The pairs of components drawn, one panel each.
    fn projections(&self) -> Vec<(usize, usize)> {
        if self.dims() >= 3 {
            vec![(0, 1), (0, 2), (1, 2)]
        } else {
            vec![(0, 1)]
        }
    }

    fn axis(&self, k: usize) -> &str {
        self.positions
            .axes
            .get(k)
            .map(String::as_str)
            .unwrap_or("(none)")
    }

    fn same_as_nominal(&self) -> bool {
        let p = self.positions;
        p.nominal.len() == p.target.len()
            && p.nominal.iter().zip(&p.target).all(|(a, b)| {
                a.len() == b.len()
                    && a.iter()
                        .zip(b)
                        .all(|(x, y)| (x - y).abs() <= 1e-9 * (1.0 + x.abs()))
            })
    }

    /// Heading marks are drawn: a unicycle run in the plane.
    fn has_headings(&self) -> bool {
        self.dims() == 2 && self.positions.headings.iter().any(|h| !h.is_empty())
    }

    fn legend(&self) -> Vec<Entry> {
        let agents = &self.meta.agents;
        let mut e: Vec<Entry> = agents
            .iter()
            .enumerate()
            .map(|(i, a)| {
                Entry::new(
                    a.label(),
                    Swatch::LineMark {
                        colour: style::agent_colour(agents, i),
                        shape: style::role_shape(a.leader),
                        filled: true,
                        dashed: false,
                    },
                )
            })
            .collect();
        let black = RGBColor(60, 60, 60);
        e.push(Entry::new(
            "start (t = 0 s)",
            Swatch::Mark {
                shape: Shape::Circle,
                colour: black,
                filled: false,
            },
        ));
        let end = format!("end (t = {} s)", style::tick(self.meta.duration));
        if agents.iter().any(|a| a.leader) {
            e.push(Entry::new(
                format!("{end}, leader"),
                Swatch::Mark {
                    shape: Shape::Triangle,
                    colour: black,
                    filled: true,
                },
            ));
        }
        if agents.iter().any(|a| !a.leader) {
            e.push(Entry::new(
                format!("{end}, follower"),
                Swatch::Mark {
                    shape: Shape::Square,
                    colour: black,
                    filled: true,
                },
            ));
        }
        if self.has_headings() {
            e.push(Entry::new(
                "heading θᵢ",
                Swatch::Line {
                    colour: black,
                    width: style::LINE,
                    dashed: false,
                },
            ));
        }
        e.push(Entry::new(
            "nominal formation",
            Swatch::LineMark {
                colour: style::NOMINAL,
                shape: Shape::Circle,
                filled: true,
                dashed: true,
            },
        ));
        let target = if self.same_as_nominal() {
            "target = nominal formation".to_owned()
        } else {
            format!("target: {}", self.positions.target_name)
        };
        e.push(Entry::new(
            target,
            Swatch::LineMark {
                colour: style::TARGET,
                shape: Shape::Diamond,
                filled: false,
                dashed: false,
            },
        ));
        e
    }
}

impl Figure for TrajectoriesFigure<'_> {
    fn stem(&self) -> &'static str {
        "trajectories"
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let title = format!("{}: agent trajectories", self.meta.title);
        let body = canvas::titled(root, &title)?;
        let projections = self.projections();
        if projections.len() >= 3 {
            let cells = canvas::grid(&body, 2, 2, 0);
            for (cell, &(a, b)) in cells.iter().zip(&projections) {
                self.panel(cell, a, b)?;
            }
            if let Some(cell) = cells.get(3) {
                legend::column(
                    &cell.margin(PANEL_HEAD + 8, 10, 30, 10),
                    None,
                    &self.legend(),
                )?;
            }
        } else {
            let (w, _) = body.dim_in_pixel();
            let (plot, side) = body.split_horizontally(w.saturating_sub(LEGEND_W));
            for &(a, b) in &projections {
                self.panel(&plot, a, b)?;
            }
            legend::column(&side.margin(PANEL_HEAD + 8, 10, 4, 6), None, &self.legend())?;
        }
        Ok(())
    }
}

impl TrajectoriesFigure<'_> {
    /// Arrows of length `len` along every agent's heading at evenly spaced rows and
    /// at its last row.
    fn heading_marks<DB: DrawingBackend>(
        &self,
        chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
        len: f64,
    ) -> Result<()> {
        let pos = self.positions;
        for (i, (path, heads)) in pos.paths.iter().zip(&pos.headings).enumerate() {
            let colour = style::agent_colour(&self.meta.agents, i).mix(0.9);
            let rows = path.len().min(heads.len());
            if rows == 0 {
                continue;
            }
            let stride = (rows / HEADING_MARKS).max(1);
            let marks = (0..rows).step_by(stride).chain(std::iter::once(rows - 1));
            for r in marks {
                let (Some(&x), Some(&y), th) = (path[r].first(), path[r].get(1), heads[r]) else {
                    continue;
                };
                if !(x.is_finite() && y.is_finite() && th.is_finite()) {
                    continue;
                }
                let tip = (x + len * th.cos(), y + len * th.sin());
                let barb = |a: f64| {
                    let b = th + std::f64::consts::PI + a;
                    (tip.0 + 0.4 * len * b.cos(), tip.1 + 0.4 * len * b.sin())
                };
                let stroke = colour.stroke_width(2);
                chart
                    .draw_series(LineSeries::new(vec![(x, y), tip], stroke))
                    .map_err(de)?;
                chart
                    .draw_series(LineSeries::new(vec![barb(0.5), tip, barb(-0.5)], stroke))
                    .map_err(de)?;
            }
        }
        Ok(())
    }

    /// One projection onto components `a` (across) and `b` (up).
    fn panel<DB: DrawingBackend>(
        &self,
        cell: &DrawingArea<DB, Shift>,
        a: usize,
        b: usize,
    ) -> Result<()> {
        let pos = self.positions;
        let agents = &self.meta.agents;
        let unit = |k: usize| -> String {
            match self.positions.axes.get(k) {
                Some(name) => format!("{name} (m)"),
                None => "(none)".to_owned(),
            }
        };
        let (head, area) = cell.split_vertically(PANEL_HEAD);
        let (hw, hh) = head.dim_in_pixel();
        head.draw_text(
            &format!("{}–{} plane", self.axis(a), self.axis(b)),
            &style::anchored(style::bold(PANEL_TITLE), HPos::Center, VPos::Center),
            (hw as i32 / 2 + 30, hh as i32 / 2 + 2),
        )
        .map_err(de)?;

        let get = |p: &[f64], k: usize| p.get(k).copied().unwrap_or(0.0);
        let all = || {
            pos.paths
                .iter()
                .flatten()
                .chain(pos.nominal.iter())
                .chain(pos.target.iter())
        };
        let xb = axes::bounds(all().map(|p| get(p, a)));
        let yb = axes::bounds(all().map(|p| get(p, b)));
        let xr = axes::linear(xb, 0.06, (-1.0, 1.0));
        let yr = axes::linear(yb, 0.06, (-1.0, 1.0));

        let (margin_l, margin_r, margin_t, margin_b) = (6u32, 16u32, 4u32, 6u32);
        let x_area = TICK + LABEL + 24;
        let y_area = TICK * 2 + LABEL + 26;
        let (cw, ch) = area.dim_in_pixel();
        let pw = cw.saturating_sub(margin_l + margin_r + y_area);
        let ph = ch.saturating_sub(margin_t + margin_b + x_area);
        let (xr, yr) = axes::equal_aspect(xr, yr, pw, ph);

        let mut chart = ChartBuilder::on(&area)
            .margin_left(margin_l)
            .margin_right(margin_r)
            .margin_top(margin_t)
            .margin_bottom(margin_b)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(xr.clone(), yr.clone())
            .map_err(de)?;
        let (xl, yl) = (unit(a), unit(b));
        chart
            .configure_mesh()
            .label_style(style::text(TICK))
            .axis_desc_style(style::text(LABEL))
            .x_labels(8)
            .y_labels(8)
            .x_label_formatter(&|v| style::tick(*v))
            .y_label_formatter(&|v| style::tick(*v))
            .x_desc(xl.as_str())
            .y_desc(yl.as_str())
            .bold_line_style(style::GRID)
            .light_line_style(RGBColor(246, 246, 246))
            .draw()
            .map_err(de)?;

        let pt = |p: &[f64]| -> Option<(f64, f64)> {
            let (x, y) = (get(p, a), get(p, b));
            (x.is_finite() && y.is_finite()).then_some((x, y))
        };
        let vertex = |set: &[Vec<f64>], i: usize| set.get(i).and_then(|p| pt(p));

        // Nominal formation: grey dashed edges, grey dots.
        for &(i, j) in &pos.edges {
            if let (Some(p), Some(q)) = (vertex(&pos.nominal, i), vertex(&pos.nominal, j)) {
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![p, q],
                        7,
                        5,
                        style::NOMINAL.stroke_width(2),
                    ))
                    .map_err(de)?;
            }
        }
        let plot = chart.plotting_area();
        for p in pos.nominal.iter().filter_map(|p| pt(p)) {
            plot.draw(&style::marker(p, Shape::Circle, 4, style::NOMINAL, true))
                .map_err(de)?;
        }

        // Trajectories.
        for (i, path) in pos.paths.iter().enumerate() {
            let colour = style::agent_colour(agents, i);
            let pts: Vec<(f64, f64)> = path
                .iter()
                .map(|p| pt(p).unwrap_or((f64::NAN, f64::NAN)))
                .collect();
            for run in axes::runs(&axes::thin(&pts, MAX_POINTS)) {
                let px: Vec<(i32, i32)> = run.iter().map(|p| chart.backend_coord(p)).collect();
                for piece in axes::unkinked(&run, &px) {
                    chart
                        .draw_series(LineSeries::new(piece, colour.stroke_width(style::LINE)))
                        .map_err(de)?;
                }
            }
        }

        if self.has_headings() {
            let span = (xr.end - xr.start).max(yr.end - yr.start);
            self.heading_marks(&mut chart, HEADING_LEN * span)?;
        }

        // Target formation: black edges and diamonds, over the trajectories.
        for &(i, j) in &pos.edges {
            if let (Some(p), Some(q)) = (vertex(&pos.target, i), vertex(&pos.target, j)) {
                chart
                    .draw_series(LineSeries::new(
                        vec![p, q],
                        style::TARGET.mix(0.6).stroke_width(2),
                    ))
                    .map_err(de)?;
            }
        }
        let plot = chart.plotting_area();
        for p in pos.target.iter().filter_map(|p| pt(p)) {
            plot.draw(&style::marker(p, Shape::Diamond, 9, style::TARGET, false))
                .map_err(de)?;
        }

        // Start and end of every agent.
        for (i, path) in pos.paths.iter().enumerate() {
            let colour = style::agent_colour(agents, i);
            let leader = agents.get(i).is_some_and(|k| k.leader);
            if let Some(p) = path.iter().find_map(|p| pt(p)) {
                plot.draw(&style::marker(p, Shape::Circle, 6, colour, false))
                    .map_err(de)?;
            }
            if let Some(p) = path.iter().rev().find_map(|p| pt(p)) {
                plot.draw(&style::marker(
                    p,
                    style::role_shape(leader),
                    6,
                    colour,
                    true,
                ))
                .map_err(de)?;
            }
        }
        if pos.paths.iter().all(|p| p.is_empty()) {
            canvas::note(
                &chart.plotting_area().strip_coord_spec(),
                "no trajectory recorded",
            )?;
        }
        Ok(())
    }
}
