//! `simulate --record`: the in-process reference recorded as it runs — every
//! broadcast encoded with wire's codec as the agent's process encodes it (its
//! initial broadcast and one per event), the events, and the decoded channels and
//! state rows at the trace's rate (every `--trace-every`-th instant and the last).
//!
//! Why this exists: the reference has no wire; this makes the bytes the agents
//! would have published, so that a `simulate` recording and a lockstep `run`'s
//! carry the same sample channels (send times aside: here `sent_unix_ns` and the
//! publish time are the virtual log time k·dt). Written synchronously through
//! [`record::Sink`] (the reference waits for the disk: nothing is dropped).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use control::reference::Reference;
use control::trace::AgentTrace;
use control::Sample;
use design::config::{Plan, Swarm};
use record::{RecordMeta, RecordStats, Sink, StateRow};
use wire::keys::RunKeys;
use wire::SampleMsg;

use super::files::instant_ns;
use super::frames::Frames;

/// The run id in a `simulate` recording's key expressions.
pub const RUN_ID: &str = "simulate";

/// A `simulate` recording of one plan.
pub struct InProcess<'a> {
    path: PathBuf,
    sink: Sink,
    frames: Frames<'a>,
    dt: f64,
    every: u64,
    keys: Vec<String>,
    msg: SampleMsg,
    /// Events published so far, per agent.
    events: Vec<u64>,
    /// Events since the last row written, per agent.
    since_row: Vec<u64>,
    /// One row of each agent's trace (cleared after every row).
    one: Vec<AgentTrace>,
    rows: Vec<StateRow>,
}

impl<'a> InProcess<'a> {
    /// Creates `path` (the error names it) for `plan`, state rows every `every`-th
    /// instant.
    pub fn create(
        path: &Path,
        swarm: &'a Swarm,
        plan: &'a Plan,
        meta: RecordMeta,
        every: u64,
    ) -> Result<InProcess<'a>> {
        let sink = Sink::create(path, meta)?;
        let keys = RunKeys::new(RUN_ID).map_err(anyhow::Error::msg)?;
        let every = every.max(1);
        Ok(InProcess {
            path: path.to_path_buf(),
            sink,
            frames: Frames::new(swarm, plan, plan.steps as u64 / every + 1),
            dt: swarm.dt,
            every,
            keys: (1..=swarm.n).map(|id| keys.sample(id)).collect(),
            msg: SampleMsg {
                agent: 0,
                instant: 0,
                initial: false,
                events: 0,
                sent_unix_ns: 0,
                state: Vec::new(),
                comp: Vec::new(),
            },
            events: vec![0; swarm.n],
            since_row: vec![0; swarm.n],
            one: (0..swarm.n)
                .map(|i| AgentTrace::new(&design::trace_meta(swarm, i)))
                .collect(),
            rows: Vec::with_capacity(swarm.n),
        })
    }

    fn publish(&mut self, i: usize, k: u64, initial: bool, s: &Sample) -> Result<()> {
        let log = instant_ns(k, self.dt, 1.0);
        let msg = &mut self.msg;
        msg.agent = i as u32 + 1;
        msg.instant = k;
        msg.initial = initial;
        msg.events = if initial { 0 } else { self.events[i] };
        msg.sent_unix_ns = log;
        msg.state.clear();
        msg.state.extend(s.state.iter().copied());
        msg.comp.clear();
        msg.comp.extend(s.comp.iter().copied());
        let bytes = wire::encode(&*msg);
        self.sink
            .sample(i as u32 + 1, &self.keys[i], &bytes, log, log)?;
        Ok(())
    }

    /// The initial broadcasts (instant 0), before the first instant.
    pub fn initial(&mut self, sim: &Reference) -> Result<()> {
        for (i, s) in sim.initial_broadcasts().iter().enumerate() {
            self.publish(i, 0, true, s)?;
        }
        Ok(())
    }

    /// The broadcasts of instant `k` (call after `sim.decide()`), and their events.
    pub fn broadcasts(&mut self, sim: &Reference, k: u64) -> Result<()> {
        for (i, s) in sim.broadcasts() {
            let i = *i;
            self.events[i] += 1;
            self.since_row[i] += 1;
            self.publish(i, k, false, s)?;
            let log = instant_ns(k, self.dt, 1.0);
            self.sink.event(i as u32 + 1, k, k as f64 * self.dt, log)?;
        }
        Ok(())
    }

    /// The state rows and the scene at instant `k`, if it is a trace row (every
    /// `every`-th instant and the `last`).
    pub fn row(&mut self, sim: &Reference, k: u64, last: bool) -> Result<()> {
        if !k.is_multiple_of(self.every) && !last {
            return Ok(());
        }
        self.rows.clear();
        for (i, t) in self.one.iter_mut().enumerate() {
            clear(t);
            t.record(k, sim.nodes[i].agent(), false);
            let mut row = record::export::state_row(t, 0);
            row.events = std::mem::take(&mut self.since_row[i]);
            self.rows.push(row);
        }
        let log = instant_ns(k, self.dt, 1.0);
        self.frames
            .row(&mut self.sink, k, log, &self.rows, last)
            .map_err(Into::into)
    }

    /// Closes the file (summary, indexes); its path and what it holds.
    pub fn finish(self) -> Result<(PathBuf, RecordStats)> {
        let stats = self
            .sink
            .finish(0, 0)
            .with_context(|| format!("writing the recording {}", self.path.display()))?;
        Ok((self.path, stats))
    }
}

/// Empties a trace, keeping its allocations (one row at a time).
pub(super) fn clear(t: &mut AgentTrace) {
    t.ks.clear();
    t.p.clear();
    t.z.clear();
    t.y.clear();
    t.adaptive.clear();
    t.extra.clear();
    t.event.clear();
}

/// `simulate --record BASE`: plan `plan`'s recording (one file per plan of `plans`).
pub fn for_plan<'a>(
    base: &Path,
    swarm: &'a Swarm,
    plan: &'a Plan,
    plans: &[Plan],
    every: u64,
) -> Result<InProcess<'a>> {
    let path = super::files::plan_path(base, &plan.name, plans.len());
    let config = Path::new(&swarm.name);
    let meta = super::files::meta(swarm, plan, "in-process", RUN_ID, config);
    InProcess::create(&path, swarm, plan, meta, every)
        .with_context(|| format!("creating the recording {}", path.display()))
}

/// Prints what a finished recording holds (unless `quiet`).
pub fn report(done: Result<(PathBuf, RecordStats)>, quiet: bool) -> Result<()> {
    let (path, stats) = done?;
    if !quiet {
        println!(
            "recording {} ({} messages, {:.1} MB)",
            path.display(),
            stats.total(),
            stats.bytes as f64 / 1e6
        );
    }
    Ok(())
}
