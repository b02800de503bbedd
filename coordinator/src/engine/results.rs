//! A plan's results, in the same shape as `simulate`'s: `report.json` built with
//! `report::build_report` from the agents' final statuses plus what the
//! coordinator counted on the wire, `events.csv` from the instants seen on the wire,
//! and `trace.csv` merged from the agents' own trace files (a restarted agent's
//! pieces stitched into one first, `stitch.rs`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use control::trace::{AgentTrace, FIGURE_ROWS};
use design::config::{Plan, Swarm};
use nalgebra::DVector;
use report::merge_agent_csvs;
use report::{
    build_report, targets_at, AgentOutcome, AgentWire, ControlTotals, Formed, Report, Tracker,
};
use wire::Mode;

use super::inbox::WireCounts;
use super::state::PlanRun;
use crate::output;

/// The report of a finished plan (every final status is in).
pub fn assemble(run: &PlanRun<'_>, pids: &[u32], wall_s: f64) -> Result<Report> {
    let swarm = run.swarm;
    let d = swarm.system.dim();
    let spread = run.opts.hosts.is_some();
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
            links: f.links.clone(),
            plant_extras: f.plant_extras.clone(),
        });
        wire.push(AgentWire {
            events_counted: run.inbox.wire.events[i].len() as u64,
            events_reported: f.event_steps.len() as u64,
            bytes_sent: f.bytes_sent,
            pid,
            dropped_samples: f.dropped_samples,
            foreign_samples: f.foreign_samples,
            stale_samples: f.stale_samples,
            foreign_controls: f.foreign_controls,
            foreign_on_key: run.inbox.wire.foreign_on_key[i],
            stale_on_key: run.inbox.wire.stale_on_key[i],
            cpu_s: f.cpu_s,
            cpu_setup_s: f.cpu_setup_s,
            max_rss_kib: f.max_rss_kib,
            private_kib: f.private_kib,
            restarts: run.restarts.count[i],
            rejoin_ms: run.restarts.rejoin[i]
                .iter()
                .map(|d| d.as_secs_f64() * 1e3)
                .collect(),
            tick_overruns: f.tick_overruns,
            latency_p50_us: f.latency_p50_us,
            latency_p99_us: f.latency_p99_us,
            host: spread.then(|| run.fleet.host_of(i + 1).to_owned()),
        });
    }
    let control = ControlTotals {
        sent: run.control.sent,
        received: run.inbox.wire.status_received,
        bytes_sent: run.control.bytes,
        bytes_received: run.inbox.wire.status_bytes,
        malformed_samples: run.inbox.wire.malformed_samples,
        foreign_samples: run.inbox.wire.foreign_on_key.iter().sum::<u64>()
            + run.inbox.wire.foreign_elsewhere,
        stale_samples: run.inbox.wire.stale_on_key.iter().sum(),
        foreign_status: run.inbox.wire.foreign_status,
    };
    let mode = match run.opts.mode {
        Mode::Lockstep => "lockstep",
        Mode::Realtime => "realtime",
    };
    let mut report = build_report(
        swarm,
        run.plan,
        mode,
        &outcomes,
        Some(wire),
        Some(control),
        wall_s,
    );
    if spread {
        let hosts: Vec<String> = (1..=swarm.n)
            .map(|id| run.fleet.host_of(id).to_owned())
            .collect();
        let from: Vec<&[wire::SenderLatency]> = run
            .finals
            .iter()
            .map(|f| f.as_ref().map_or(&[][..], |f| &f.latency_from[..]))
            .collect();
        report.latency_by_host_pair = report::host_pair_latency(&hosts, &from);
    }
    Ok(report)
}

/// Agents up to this many get their traces merged into one `trace.csv` (one open
/// file per agent while merging); larger swarms keep `trace/agent-<id>.csv` only.
pub const MERGE_LIMIT: usize = 200;

/// Writes `report.json` (with `formed`, judged at `tolerance` from the agents' traces),
/// `events.csv` (as seen on the wire), `trace.csv` (streamed from the agents' own trace
/// files) and the figures (from a decimated read of them, with the linear plant's
/// traces beside a unicycle run's); returns the figures' paths. Memory does not grow
/// with the run's length.
#[allow(clippy::too_many_arguments)]
pub fn write(
    dir: &Path,
    swarm: &Swarm,
    plan: &Plan,
    report: &mut Report,
    wire: &WireCounts,
    trace_every: u64,
    tolerance: f64,
    linear: Option<&[AgentTrace]>,
) -> Result<Vec<PathBuf>> {
    let path_of = |i: usize| dir.join("trace").join(format!("agent-{}.csv", i + 1));
    let open = |i: usize| {
        let path = path_of(i);
        std::fs::File::open(&path)
            .map(std::io::BufReader::new)
            .with_context(|| format!("opening agent {}'s trace {}", i + 1, path.display()))
    };
    let whole = stitch_restarted(dir, swarm, report, trace_every);
    // Stopped for an overload, the agents stopped at instants of their own: their
    // traces end apart, and only the final states can judge.
    let stopped = report.pace.as_ref().is_some_and(|p| p.stopped);
    let traced = whole && !stopped;
    report.formed = Some(formed(swarm, plan, report, tolerance, traced, &open)?);
    output::write_report(dir, report)?;
    output::write_events(dir, &wire.events, swarm.dt)?;
    if stopped {
        tracing::warn!(
            "the run was stopped for an overload, its agents at different instants: trace.csv \
             and the trace figures are not written; each agent's own trace is in {}",
            dir.join("trace").display()
        );
        return Ok(Vec::new());
    }
    if !whole {
        tracing::warn!(
            "a restarted agent's trace could not be stitched whole: trace.csv and the trace \
             figures are not written; see {}",
            dir.join("trace").display()
        );
        return Ok(Vec::new());
    }
    if swarm.n <= MERGE_LIMIT {
        let mut parts = Vec::with_capacity(swarm.n);
        for i in 0..swarm.n {
            parts.push((design::trace_meta(swarm, i), open(i)?));
        }
        let path = dir.join("trace.csv");
        let file =
            std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        merge_agent_csvs(parts, std::io::BufWriter::new(file))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let keep = figure_keep(plan.steps as u64, trace_every);
    let mut traces = Vec::with_capacity(swarm.n);
    for i in 0..swarm.n {
        let trace = report::read_csv(&design::trace_meta(swarm, i), keep, open(i)?)
            .with_context(|| format!("reading {}", path_of(i).display()))?;
        traces.push(trace);
    }
    crate::figures::write_scenario_figures_with(dir, swarm, plan, report, &traces, linear)
}

/// Stitches the trace of every restarted agent of `report` into one whole
/// `trace/agent-<id>.csv` (`stitch.rs`), saying what was held; whether every trace
/// is whole now.
pub fn stitch_restarted(dir: &Path, swarm: &Swarm, report: &Report, trace_every: u64) -> bool {
    let trace_dir = dir.join("trace");
    let mut whole = true;
    for a in &report.agents {
        let restarts = a.wire.as_ref().map_or(0, |w| w.restarts);
        if restarts == 0 {
            continue;
        }
        match super::stitch::stitch_agent(&trace_dir, a.id, restarts, trace_every, swarm.dt) {
            Ok(st) if st.held.is_empty() => {}
            Ok(st) => tracing::warn!(
                "agent {}'s trace holds its last row over {} traced instants it had no row \
                 for (down, or unwritten when it was killed): instants {:?}",
                a.id,
                st.held_rows(trace_every),
                st.held
            ),
            Err(e) => {
                tracing::warn!("{e:#}");
                whole = false;
            }
        }
    }
    whole
}

/// Whether the run formed and since when: the largest error over the agents at every
/// row of their traces (`traced`: every agent has one whole trace, else t_ε is
/// unknown and only the final states judge), one agent's trace in memory at a time.
fn formed<R: std::io::Read>(
    swarm: &Swarm,
    plan: &Plan,
    report: &Report,
    tolerance: f64,
    traced: bool,
    open: &dyn Fn(usize) -> Result<R>,
) -> Result<Formed> {
    let mut tracker = Tracker::new(swarm, plan, tolerance);
    if traced {
        let mut worst: BTreeMap<u64, f64> = BTreeMap::new();
        for i in 0..swarm.n {
            let trace = report::read_csv(&design::trace_meta(swarm, i), 1, open(i)?)
                .with_context(|| format!("reading agent {}'s trace", i + 1))?;
            for (r, &k) in trace.ks.iter().enumerate() {
                let target = &targets_at(swarm, plan, (k as usize).min(plan.steps - 1))[i];
                let e: f64 = trace
                    .p_at(r)
                    .iter()
                    .zip(target.iter())
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>()
                    .sqrt();
                let slot = worst.entry(k).or_insert(0.0);
                // NaN never compares above: keep it, it is "not within".
                if e.is_nan() || e > *slot {
                    *slot = e;
                }
            }
        }
        for (k, e) in worst {
            tracker.observe(k, e);
        }
    }
    let end = report.final_leader_error.max(report.final_follower_error);
    Ok(tracker.finish(plan.steps as u64, end, traced))
}

/// The rows to keep of a trace written every `every` instants so that about
/// `FIGURE_ROWS` remain.
fn figure_keep(steps: u64, every: u64) -> usize {
    let rows = steps / every.max(1) + 1;
    rows.div_ceil(FIGURE_ROWS).max(1) as usize
}
