//! Results people can look at: the figures of every scenario of a run, as PNG and
//! SVG, and `summary.md` for the whole run.
//!
//! Per scenario directory, after the paper's Section IV:
//!
//! * `trajectories` (Figs. 2 and 6): the agents' true positions over the run, the
//!   nominal formation and the target formation Γaᵢ + b with the graph's edges;
//! * `events` (Figs. 3 and 7): the triggering instants of every agent;
//! * `errors` (Figs. 4 and 8): leaders' ‖pᵢ − p*ᵢ‖, followers' ‖ξᵢ‖ (state
//!   scheme) or ‖ηᵢ‖ (output scheme), and the observer errors ‖δᵢ‖, log scale;
//! * `adaptive` (Figs. 5 and 9): γᵢ of the leaders, φᵢ, ϕᵢ, dᵢ of the followers;
//! * `event-counts` (Tables 2 and 3): events per agent beside the paper's;
//! * `vehicles` (unicycle plant only): formation errors on the unicycles beside the
//!   linear plant's, headings and speeds; the trajectories then carry heading marks.
//!
//! and, for `coordinator compare`, `tradeoff`: events against the integrated
//! formation error, one point per triggering rule and seed.
//!
//! `extract` turns a run into plain data (`model`); one module per figure draws it
//! through `canvas` onto both backends; `summary` writes the page.

mod axes;
mod canvas;
mod counts;
mod events;
mod extract;
mod legend;
mod model;
mod style;
mod summary;
mod timeseries;
mod tradeoff;
mod trajectories;
mod vehicles;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use control::trace::AgentTrace;
use design::config::{Plan, Swarm};
use report::Report;

pub use summary::{write_summary, SummaryEntry};
pub use tradeoff::{write_tradeoff, TradeoffPoint};

use canvas::render;
use counts::CountsFigure;
use events::EventsFigure;
use timeseries::TimeSeries;
use trajectories::TrajectoriesFigure;

/// The file stems of the figures of one scenario, in the order they are written.
pub const FIGURES: [&str; 5] = [
    "trajectories",
    "events",
    "errors",
    "adaptive",
    "event-counts",
];

pub use vehicles::VEHICLE_FIGURE;

/// Writes every figure of one scenario into `dir` (PNG and SVG of each) and returns their paths.
pub fn write_scenario_figures(
    dir: &Path,
    swarm: &Swarm,
    plan: &Plan,
    report: &Report,
    traces: &[AgentTrace],
) -> Result<Vec<PathBuf>> {
    write_scenario_figures_with(dir, swarm, plan, report, traces, None)
}

/// [`write_scenario_figures`], and on the unicycle plant the `vehicles` figure,
/// with the errors of the linear plant's run (`linear`, its traces) when given.
pub fn write_scenario_figures_with(
    dir: &Path,
    swarm: &Swarm,
    plan: &Plan,
    report: &Report,
    traces: &[AgentTrace],
    linear: Option<&[AgentTrace]>,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let data = extract::extract(swarm, plan, report, traces);
    let meta = &data.meta;
    let mut paths = Vec::with_capacity(2 * FIGURES.len());
    paths.extend(render(
        dir,
        &TrajectoriesFigure {
            meta,
            positions: &data.positions,
        },
    )?);
    paths.extend(render(
        dir,
        &EventsFigure {
            meta,
            events: &data.events,
        },
    )?);
    let errors_title = match swarm.scheme {
        design::config::Scheme::State => "formation errors",
        design::config::Scheme::Output => "formation and observer errors",
    };
    paths.extend(render(
        dir,
        &TimeSeries {
            stem: "errors",
            title: format!("{}: {}", meta.title, errors_title),
            meta,
            panels: data.errors.clone(),
            cols: 1,
        },
    )?);
    paths.extend(render(
        dir,
        &TimeSeries {
            stem: "adaptive",
            title: format!("{}: adaptive parameters", meta.title),
            meta,
            panels: data.adaptive.clone(),
            cols: 2,
        },
    )?);
    paths.extend(render(
        dir,
        &CountsFigure {
            meta,
            counts: &data.counts,
        },
    )?);
    let panels = vehicles::panels(swarm, plan, traces, linear);
    if !panels.is_empty() {
        paths.extend(render(
            dir,
            &TimeSeries {
                stem: VEHICLE_FIGURE,
                title: format!("{}: unicycles against the linear plant", meta.title),
                meta,
                panels,
                cols: 2,
            },
        )?);
    }
    Ok(paths)
}
