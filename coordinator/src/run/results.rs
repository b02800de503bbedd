//! A plan's results, in the same shape as `simulate`'s: `report.json` built with
//! `common::report::build_report` from the agents' final statuses plus what the
//! coordinator counted on the wire, `events.csv` from the instants seen on the wire,
//! and `trace.csv` merged from the agents' own trace files.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use common::config::{Plan, Swarm};
use common::report::{build_report, AgentOutcome, AgentWire, ControlTotals, Report};
use common::trace::AgentTrace;
use common::wire::Mode;
use nalgebra::DVector;

use super::inbox::WireCounts;
use super::plan::PlanRun;
use crate::output;

/// The report of a finished plan (every final status is in).
pub fn assemble(run: &PlanRun<'_>, pids: &[u32], wall_s: f64) -> Result<Report> {
    let swarm = run.swarm;
    let d = swarm.system.dim();
    let mut outcomes = Vec::with_capacity(swarm.n);
    let mut wire = Vec::with_capacity(swarm.n);
    for i in 0..swarm.n {
        let Some(f) = &run.finals[i] else {
            bail!("agent {} sent no final status", i + 1);
        };
        if f.p_final.len() != d {
            bail!(
                "agent {}: final state has {} components, expected {d}",
                i + 1,
                f.p_final.len()
            );
        }
        let pid = pids.get(i).copied().unwrap_or(f.pid);
        if f.pid != pid {
            tracing::warn!("agent {} reports pid {}, spawned as {pid}", i + 1, f.pid);
        }
        outcomes.push(AgentOutcome {
            events: f.event_steps.clone(),
            p_final: DVector::from_column_slice(&f.p_final),
            adaptive: f.adaptive,
        });
        wire.push(AgentWire {
            events_counted: run.inbox.wire.events[i].len() as u64,
            events_reported: f.event_steps.len() as u64,
            bytes_sent: f.bytes_sent,
            pid,
            dropped_samples: f.dropped_samples,
            tick_overruns: f.tick_overruns,
            latency_p50_us: f.latency_p50_us,
            latency_p99_us: f.latency_p99_us,
        });
    }
    let control = ControlTotals {
        sent: run.control.sent,
        received: run.inbox.wire.status_received,
        bytes_sent: run.control.bytes,
        bytes_received: run.inbox.wire.status_bytes,
        malformed_samples: run.inbox.wire.malformed_samples,
    };
    let mode = match run.opts.mode {
        Mode::Lockstep => "lockstep",
        Mode::Realtime => "realtime",
    };
    Ok(build_report(
        swarm,
        run.plan,
        mode,
        &outcomes,
        Some(wire),
        Some(control),
        wall_s,
    ))
}

/// Writes `report.json`, `events.csv` (as seen on the wire), `trace.csv` and the
/// figures; returns the figures' paths.
pub fn write(
    dir: &Path,
    swarm: &Swarm,
    plan: &Plan,
    report: &Report,
    wire: &WireCounts,
) -> Result<Vec<PathBuf>> {
    output::write_report(dir, report)?;
    output::write_events(dir, &wire.events, swarm.dt)?;
    let mut traces = Vec::with_capacity(swarm.n);
    for i in 0..swarm.n {
        let path = dir.join("trace").join(format!("agent-{}.csv", i + 1));
        let file = std::fs::File::open(&path)
            .with_context(|| format!("opening agent {}'s trace {}", i + 1, path.display()))?;
        let trace = AgentTrace::read_csv(swarm, i, std::io::BufReader::new(file))
            .with_context(|| format!("reading {}", path.display()))?;
        traces.push(trace);
    }
    output::write_trace(dir, &traces, swarm.dt)?;
    crate::figures::write_scenario_figures(dir, swarm, plan, report, &traces)
}
