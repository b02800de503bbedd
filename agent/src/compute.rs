//! One agent's own computation, without network I/O: the [`Node`] of `control` (the
//! very type the in-process reference steps), the targets the coordinator gave it
//! by epoch, and its trace, streamed to disk as it goes.
//!
//! The step semantics are those of `control::reference::Reference`, restricted to one node:
//! at instant tₖ, [`Core::decide`] is steps (a) and (b) and [`Core::advance`] is step
//! (c). The lockstep and real-time loops only differ in which neighbour samples they
//! hand to [`Core::hold`] between the two.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use control::trace::{AgentCsv, TraceMeta};
use control::Node;
use control::Sample;
use nalgebra::DVector;
use wire::AgentSlice;
use wire::FinalStatus;
use wire::Role;

use crate::AgentError;

/// A target p*ᵢ and its compensation vᵢ, held from instant `from_instant` on.
#[derive(Debug, Clone)]
struct Target {
    from_instant: u64,
    p: DVector<f64>,
    v: DVector<f64>,
}

/// The trace file being written, if any.
struct TraceOut {
    path: PathBuf,
    csv: AgentCsv<BufWriter<File>>,
}

/// The state of one agent process's computation.
pub(crate) struct Core {
    node: Node,
    /// Agents in the swarm (ids 1..=n).
    n: usize,
    d: usize,
    m: usize,
    /// Euler step, s (the plant reports its figures in seconds).
    dt: f64,
    /// Targets by epoch (leaders only).
    targets: BTreeMap<u32, Target>,
    epoch: Option<u32>,
    trace: Option<TraceOut>,
    trace_error: Option<AgentError>,
    /// CPU seconds used before the first instant (start-up: session, slice, set-up).
    cpu_at_start: Option<f64>,
}

impl Core {
    /// The agent of `slice` at its initial state; with `out`, its trace goes to
    /// `out/trace/agent-<id>.csv`, every `trace_every`-th instant.
    pub fn new(
        slice: &AgentSlice,
        out: Option<&Path>,
        trace_every: u64,
    ) -> Result<Core, AgentError> {
        let node = Node::new(slice).map_err(|e| AgentError::Slice {
            id: slice.id as usize,
            message: e.to_string(),
        })?;
        let trace = match out {
            None => None,
            Some(dir) => {
                let tdir = dir.join("trace");
                let path = tdir.join(format!("agent-{}.csv", slice.id));
                let err = |e: &dyn std::fmt::Display| AgentError::Trace {
                    path: path.display().to_string(),
                    message: e.to_string(),
                };
                std::fs::create_dir_all(&tdir).map_err(|e| err(&e))?;
                let file = File::create(&path).map_err(|e| err(&e))?;
                let csv = AgentCsv::new(
                    TraceMeta::of_slice(slice),
                    trace_every,
                    BufWriter::new(file),
                )
                .map_err(|e| err(&e))?;
                Some(TraceOut { path, csv })
            }
        };
        Ok(Core {
            node,
            n: slice.n as usize,
            d: slice.dim(),
            m: slice.inputs(),
            dt: slice.dt,
            targets: BTreeMap::new(),
            epoch: None,
            trace,
            trace_error: None,
            cpu_at_start: None,
        })
    }

    /// 1-based id.
    pub fn id(&self) -> usize {
        self.node.id()
    }

    pub fn role(&self) -> Role {
        self.node.role()
    }

    /// Real time: this agent's tick phase within a period of `period_ns`, spread
    /// evenly over the swarm by id. Agents do not all wake at the same instant (as
    /// physical agents with their own clocks would not), so a tick's work does not
    /// queue behind n − 1 others on the same cores.
    pub fn phase_ns(&self, period_ns: u64) -> u64 {
        let n = self.n.max(1) as u128;
        ((self.id() as u128 - 1) * period_ns as u128 / n) as u64
    }

    /// 1-based ids of the neighbours, in neighbour order.
    pub fn neighbour_ids(&self) -> Vec<usize> {
        self.node.neighbour_ids().to_vec()
    }

    pub fn events(&self) -> &[u64] {
        self.node.events()
    }

    pub fn steps_done(&self) -> u64 {
        self.node.steps_done()
    }

    /// Stores the target and compensation of `epoch`, valid from `from_instant` on
    /// (leaders only).
    pub fn hold_target(
        &mut self,
        epoch: u32,
        from_instant: u64,
        target: &[f64],
        v: &[f64],
    ) -> Result<(), AgentError> {
        if self.role() != Role::Leader {
            return Err(AgentError::Protocol(format!(
                "agent {} is a follower but was sent a target",
                self.id()
            )));
        }
        if target.len() != self.d || v.len() != self.m {
            return Err(AgentError::Target(format!(
                "epoch {epoch}: {} target and {} compensation components, expected {} and {}",
                target.len(),
                v.len(),
                self.d,
                self.m
            )));
        }
        self.targets.insert(
            epoch,
            Target {
                from_instant,
                p: DVector::from_column_slice(target),
                v: DVector::from_column_slice(v),
            },
        );
        Ok(())
    }

    /// Switches to the targets of `epoch`. Returns whether the leader's target
    /// changed (at k > 0 that is a forced broadcast, as in `sim::apply_targets`).
    /// Followers hold no targets and never change.
    pub fn use_epoch(&mut self, epoch: u32) -> Result<bool, AgentError> {
        if self.role() != Role::Leader {
            return Ok(false);
        }
        let t = self
            .targets
            .get(&epoch)
            .ok_or_else(|| AgentError::Target(format!("no target received for epoch {epoch}")))?;
        self.epoch = Some(epoch);
        Ok(self.node.set_target(&t.p, &t.v))
    }

    /// The epoch in force at instant k, by the targets' `from_instant` (leaders).
    pub fn epoch_at(&self, k: u64) -> Option<u32> {
        self.targets
            .iter()
            .filter(|(_, t)| t.from_instant <= k)
            .map(|(&e, _)| e)
            .next_back()
    }

    pub fn current_epoch(&self) -> Option<u32> {
        self.epoch
    }

    /// The initial broadcast (instant 0, not an event); leaders hold their first
    /// target already.
    pub fn initial_sample(&mut self) -> Sample {
        self.node.initial_sample()
    }

    /// Stores neighbour `pos`'s initial broadcast.
    pub fn hold_initial(&mut self, pos: usize, sample: Sample) {
        self.node.hold_initial(pos, sample);
    }

    /// Neighbour `pos`'s event broadcast of instant `k`, in instant `k` (lockstep),
    /// through the channel model.
    pub fn receive(&mut self, pos: usize, k: u64, sample: Sample) {
        self.node.receive(pos, k, sample);
    }

    /// Neighbour `pos`'s event broadcast of its instant `k`, arrived at `recv_ns`
    /// (real time, Unix ns), through the channel model.
    pub fn receive_at(&mut self, pos: usize, k: u64, sample: Sample, recv_ns: u64) {
        self.node.receive_at(pos, k, sample, recv_ns);
    }

    /// Real time: holds the delayed samples due by `now_ns` (Unix ns).
    pub fn release_due(&mut self, now_ns: u64) {
        self.node.release_due(now_ns);
    }

    /// The length of an external plant's measurement (`None`: simulated here).
    pub fn measurement_len(&self) -> Option<usize> {
        self.node.measurement_len()
    }

    /// Applies an external plant's measurement of instant `k` (see `Node::measure`);
    /// it was checked on arrival (`crate::plant`), so a refusal here is a protocol
    /// error naming the agent.
    pub fn measure(&mut self, k: u64, values: &[f64]) -> Result<(), AgentError> {
        self.node.measure(values).map_err(|m| {
            AgentError::Protocol(format!(
                "agent {}: the plant's measurement of instant {k}: {m}",
                self.id()
            ))
        })
    }

    /// The input of the last step, for an external plant.
    pub fn plant_input(&self) -> Option<Vec<f64>> {
        self.node.plant_input().map(|u| u.iter().copied().collect())
    }

    /// (d, m).
    pub fn dims(&self) -> (usize, usize) {
        (self.d, self.m)
    }

    /// A restarted agent carries on at instant `k` (see `Node::resume`).
    pub fn resume(
        &mut self,
        k: u64,
        own: Option<Sample>,
        held: Vec<(usize, control::channel::Slot, Sample)>,
        events: Vec<u64>,
    ) {
        self.node.resume(k, own, held, events);
    }

    /// Whether every neighbour's initial sample is held.
    pub fn holds_all(&self) -> bool {
        self.node.holds_all()
    }

    fn record(&mut self, k: u64, event: bool, last: bool) {
        if let Some(t) = &mut self.trace {
            // Flushed at once (a no-op when no row was written): a killed agent's
            // trace keeps every row up to its death, for the stitched trace.
            let r = t.csv.record(k, self.node.agent(), event, last);
            if let Err(e) = r.and_then(|()| t.csv.flush()) {
                self.trace_error.get_or_insert(AgentError::Trace {
                    path: t.path.display().to_string(),
                    message: e.to_string(),
                });
            }
        }
    }

    /// Steps (a) and (b) of instant k (see [`Node::decide`]); records the trace row
    /// of tₖ. Returns the sample to publish, if any.
    pub fn decide(&mut self, k: u64, forced: bool) -> Option<Sample> {
        if self.cpu_at_start.is_none() {
            self.cpu_at_start = Some(own_usage().0);
        }
        let s = self.node.decide(k, forced);
        self.record(k, s.is_some(), false);
        s
    }

    /// Step (c) of the current instant: one Euler step with the samples held now;
    /// `Err` when it diverged (a quantity left non-finite).
    pub fn advance(&mut self) -> Result<(), AgentError> {
        self.node.advance().map_err(AgentError::Diverged)
    }

    /// Records the final row of the trace (the state after the last instant) and
    /// closes the file.
    pub fn finish_trace(&mut self) -> Result<(), AgentError> {
        let k = self.node.steps_done();
        self.record(k, false, true);
        if let Some(e) = self.trace_error.take() {
            return Err(e);
        }
        if let Some(t) = self.trace.take() {
            let path = t.path.display().to_string();
            t.csv.finish().map_err(|e| AgentError::Trace {
                path,
                message: e.to_string(),
            })?;
        }
        Ok(())
    }

    /// The final status sent to the coordinator; `wire` fills the wire figures.
    pub fn final_status(&self, wire: WireFigures) -> FinalStatus {
        let usage = own_usage();
        FinalStatus {
            pid: std::process::id(),
            event_steps: self.node.events().to_vec(),
            bytes_sent: wire.bytes_sent,
            dropped_samples: wire.dropped_samples,
            foreign_samples: wire.foreign_samples,
            stale_samples: wire.stale_samples,
            foreign_controls: wire.foreign_controls,
            p_final: self.node.agent().p().iter().copied().collect(),
            adaptive: self.node.agent().adaptive(),
            plant_extras: {
                let mut extras = self
                    .node
                    .agent()
                    .plant_extras(self.node.steps_done(), self.dt);
                extras.extend(wire.plant_link);
                extras
            },
            steps_done: self.node.steps_done(),
            tick_overruns: wire.tick_overruns,
            latency_p50_us: wire.latency_p50_us,
            latency_p99_us: wire.latency_p99_us,
            cpu_s: usage.0,
            cpu_setup_s: self.cpu_at_start.unwrap_or(usage.0),
            max_rss_kib: usage.1,
            private_kib: private_kib(),
            links: self.node.link_stats(),
            latency_from: wire.latency_from,
        }
    }
}

/// CPU time (user + system, s) and peak resident memory (KiB) of this process.
fn own_usage() -> (f64, u64) {
    // SAFETY: getrusage only writes into the zeroed struct we pass.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut ru) } != 0 {
        return (0.0, 0);
    }
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    (
        secs(ru.ru_utime) + secs(ru.ru_stime),
        u64::try_from(ru.ru_maxrss).unwrap_or(0),
    )
}

/// Private memory of this process now, KiB (Linux smaps_rollup), if readable.
fn private_kib() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/smaps_rollup").ok()?;
    let field = |name: &str| -> Option<u64> {
        text.lines()
            .find(|l| l.starts_with(name))?
            .split_whitespace()
            .nth(1)?
            .parse()
            .ok()
    };
    Some(field("Private_Clean:")? + field("Private_Dirty:")?)
}

/// What the agent measured on the wire, for its final status.
#[derive(Debug, Clone, Default)]
pub(crate) struct WireFigures {
    pub bytes_sent: u64,
    pub dropped_samples: u64,
    pub foreign_samples: u64,
    pub stale_samples: u64,
    pub foreign_controls: u64,
    pub tick_overruns: Option<u64>,
    pub latency_p50_us: Option<f64>,
    pub latency_p99_us: Option<f64>,
    pub latency_from: Vec<wire::SenderLatency>,
    /// What the link to an external plant counted (empty otherwise).
    pub plant_link: wire::Extras,
}
