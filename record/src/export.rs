//! A recording made after the fact, from a finished run's traces and its swarm (for
//! `coordinator export RUN_DIR --mcap FILE`).
//!
//! Why this exists: a run without `--record` still leaves every agent's trace
//! (`trace/agent-<id>.csv`); from those and the scenario, this writes the same
//! topics as a live recording. The traces carry no wire payload, so the samples are
//! **re-encoded** with wire's codec: at instant 0 the initial sample, and at every
//! row with an event a `SampleMsg` of the agent's state then (pᵢ, or zᵢ in the
//! output-based scheme) and compensation (a follower's yᵢ; a leader's vᵢ of the
//! targets in force, from the design, Remark 3), `events` counting them,
//! `sent_unix_ns` and the publish time equal to the log time (the true send times
//! are not in the trace). A trace row holds the state before that instant's Euler
//! step, the very state an event at that instant broadcasts, and its numbers are
//! written exactly, so these are the bytes the agent published except for the send
//! time. That holds only when every instant is a row (`trace_every` = 1); a
//! decimated trace cannot say which state an event broadcast, so its export has no
//! sample channels (and puts the events of a row at that row's instant).

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use control::trace::AgentTrace;
use design::{Plan, Swarm};
use wire::{Role, Scheme};

use crate::error::RecordError;
use crate::meta::{Point, RecordMeta, RecordStats, StateRow};
use crate::writer::Sink;

/// How to lay a finished run out in time.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportOptions {
    /// Log time of instant 0, ns (the run's start on the Unix clock, or 0).
    pub start_ns: u64,
    /// The run id in the samples' key expressions (`affine/<run>/agent/<id>/sample`).
    pub run_id: String,
    /// The scene (positions and edges) every `frame_every`-th trace row, and the
    /// last (states and events are written at every row).
    pub frame_every: usize,
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Exported {
    pub stats: RecordStats,
    /// Whether the samples were re-encoded (every instant in the traces).
    pub samples: bool,
}

/// Agent `trace`'s row `r` as a state row, in the trace columns' names.
pub fn state_row(trace: &AgentTrace, r: usize) -> StateRow {
    let a = trace.adaptive_at(r);
    let mut named: Vec<(&'static str, f64)> = match trace.role {
        Role::Leader => vec![("gamma", a[0])],
        Role::Follower => vec![("varphi", a[0]), ("phi", a[1]), ("d", a[2])],
    };
    named.extend(
        trace
            .extras
            .iter()
            .copied()
            .zip(trace.extra_at(r).iter().copied()),
    );
    StateRow {
        k: trace.ks[r],
        t: trace.ks[r] as f64 * trace.dt,
        p: trace.p_at(r).to_vec(),
        z: trace.z_at(r).map(<[f64]>::to_vec).unwrap_or_default(),
        y: trace.y_at(r).map(<[f64]>::to_vec).unwrap_or_default(),
        named,
        events: u64::from(trace.event[r]),
    }
}

/// The position of a state vector in the swarm's frame: its position components
/// (the third 0 in a 2-D formation).
pub fn position(swarm: &Swarm, state: &[f64]) -> Point {
    let mut out = [0.0; 3];
    for (o, &c) in out.iter_mut().zip(&swarm.position_components) {
        *o = state.get(c).copied().unwrap_or(0.0);
    }
    out
}

fn log_ns(opts: &ExportOptions, k: u64, dt: f64) -> u64 {
    opts.start_ns + (k as f64 * dt * 1e9).round() as u64
}

/// Reads the run's traces from `dir/trace/agent-<id>.csv` (as `report::read_csv`
/// does for the figures, every row kept) and writes `out`.
pub fn export_run(
    dir: &Path,
    swarm: &Swarm,
    plan: &Plan,
    out: &Path,
    meta: RecordMeta,
    opts: &ExportOptions,
) -> Result<Exported, RecordError> {
    let mut traces = Vec::with_capacity(swarm.n);
    for i in 0..swarm.n {
        let path = dir.join("trace").join(format!("agent-{}.csv", i + 1));
        let file = File::open(&path).map_err(|source| RecordError::Io {
            path: path.clone(),
            source,
        })?;
        let trace =
            report::traces::read_csv(&design::trace_meta(swarm, i), 1, BufReader::new(file))
                .map_err(|e| RecordError::Trace {
                    path: path.clone(),
                    message: e.to_string(),
                })?;
        traces.push(trace);
    }
    export_traces(swarm, plan, &traces, out, meta, opts)
}

/// Writes `out` from the agents' traces (index i: agent i + 1, every row kept).
pub fn export_traces(
    swarm: &Swarm,
    plan: &Plan,
    traces: &[AgentTrace],
    out: &Path,
    meta: RecordMeta,
    opts: &ExportOptions,
) -> Result<Exported, RecordError> {
    let format = |message: String| RecordError::Trace {
        path: out.to_owned(),
        message,
    };
    if traces.len() != swarm.n {
        return Err(format(format!(
            "{} traces for {} agents",
            traces.len(),
            swarm.n
        )));
    }
    let rows = traces.first().map_or(0, AgentTrace::len);
    if let Some(t) = traces.iter().find(|t| t.ks != traces[0].ks) {
        return Err(format(format!(
            "agent {}'s trace has other instants than agent 1's",
            t.id
        )));
    }
    let keys = wire::keys::RunKeys::new(&opts.run_id).map_err(format)?;
    let dense = traces[0].ks.iter().enumerate().all(|(r, &k)| k == r as u64);
    // vᵢ of every leader in every segment of the plan (Remark 3).
    let mut comps = Vec::with_capacity(plan.segments.len());
    for seg in &plan.segments {
        let mut v = vec![Vec::new(); swarm.n];
        for i in swarm.leaders() {
            v[i] = design::slices::leader_compensation(swarm, seg.scenario, i)
                .map_err(|e| format(e.to_string()))?
                .iter()
                .copied()
                .collect();
        }
        comps.push((seg.start_step, seg.scenario, v));
    }
    let edges: Vec<(u32, u32)> = swarm
        .edges
        .iter()
        .map(|&(i, j)| (i as u32 + 1, j as u32 + 1))
        .collect();
    let mut sink = Sink::create(out, meta)?;
    let mut events = vec![0u64; swarm.n];
    let mut msg = wire::SampleMsg {
        agent: 0,
        instant: 0,
        initial: false,
        events: 0,
        sent_unix_ns: 0,
        state: Vec::new(),
        comp: Vec::new(),
    };
    let mut seg = 0;
    let mut shown = None;
    for r in 0..rows {
        let k = traces[0].ks[r];
        let log = log_ns(opts, k, swarm.dt);
        while seg + 1 < comps.len() && comps[seg + 1].0 as u64 <= k {
            seg += 1;
        }
        // The targets at the first row and at the first row of every new segment.
        if shown != Some(seg) {
            shown = Some(seg);
            let scenario = &swarm.scenarios[comps[seg].1];
            let targets: Vec<(u32, Point)> = (0..swarm.n)
                .map(|i| {
                    (
                        i as u32 + 1,
                        position(swarm, scenario.targets[i].as_slice()),
                    )
                })
                .collect();
            sink.targets(log, &targets)?;
        }
        for (i, trace) in traces.iter().enumerate() {
            let id = i as u32 + 1;
            if trace.event[r] {
                events[i] += 1;
                sink.event(id, k, k as f64 * swarm.dt, log)?;
            }
            // The initial sample at instant 0, then this instant's event, if any.
            let initial = (r == 0).then_some((true, 0));
            let event = trace.event[r].then_some((false, events[i]));
            for (first, n) in initial.into_iter().chain(event).filter(|_| dense) {
                msg.agent = id;
                msg.instant = k;
                msg.initial = first;
                msg.events = n;
                msg.sent_unix_ns = log;
                msg.state.clear();
                msg.state.extend_from_slice(match swarm.scheme {
                    Scheme::State => trace.p_at(r),
                    Scheme::Output => trace.z_at(r).unwrap_or(&[]),
                });
                msg.comp.clear();
                match trace.role {
                    Role::Leader => msg.comp.extend_from_slice(&comps[seg].2[i]),
                    Role::Follower => msg.comp.extend_from_slice(trace.y_at(r).unwrap_or(&[])),
                }
                sink.sample(id, &keys.sample(i + 1), &wire::encode(&msg), log, log)?;
            }
            sink.state(id, log, &state_row(trace, r))?;
        }
        if r % opts.frame_every.max(1) == 0 || r + 1 == rows {
            let points: Vec<(u32, Point)> = traces
                .iter()
                .enumerate()
                .map(|(i, t)| (i as u32 + 1, position(swarm, t.p_at(r))))
                .collect();
            sink.positions(log, &points)?;
            sink.edges(log, &edges, &points)?;
        }
    }
    Ok(Exported {
        stats: sink.finish(0, 0)?,
        samples: dense,
    })
}
