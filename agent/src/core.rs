//! One agent's own computation, without any I/O: the control core's [`Agent`], the
//! samples it holds (its own last broadcast and its neighbours'), the targets the
//! coordinator gave it, its events and its trace.
//!
//! The step semantics are those of `common::sim::Reference`, restricted to one agent:
//! at instant tₖ, [`Core::decide`] is steps (a) and (b) (evaluate the trigger with the
//! samples broadcast before tₖ; on an event the new sample is the broadcast), and
//! [`Core::advance`] is step (c) (one Euler step with the samples including those of
//! tₖ). The lockstep and real-time loops only differ in which neighbour samples they
//! hand to [`Core::hold`] between the two.

use std::collections::BTreeMap;

use common::config::{Role, Swarm};
use common::control::{Agent, Sample};
use common::trace::AgentTrace;
use common::wire::FinalStatus;
use nalgebra::DVector;

use crate::AgentError;

/// A target p*ᵢ held from instant `from_instant` on.
#[derive(Debug, Clone)]
struct Target {
    from_instant: u64,
    p: DVector<f64>,
}

/// The state of one agent process's computation.
pub(crate) struct Core {
    pub swarm: Swarm,
    pub index: usize,
    agent: Agent,
    /// The agent's own last broadcast.
    own: Sample,
    /// Neighbours' last samples, in the order of `swarm.neighbours[index]`.
    nbr: Vec<Sample>,
    /// Whether `nbr[j]` has been received at all (the initial sample).
    held: Vec<bool>,
    /// Targets by epoch (leaders only).
    targets: BTreeMap<u32, Target>,
    epoch: Option<u32>,
    /// Instants of this agent's events.
    pub events: Vec<u64>,
    trace: Option<AgentTrace>,
    /// Instants completed (Euler steps taken).
    pub steps_done: u64,
}

impl Core {
    /// Agent `index` (0-based) at its initial state; `trace` records every instant.
    pub fn new(swarm: Swarm, index: usize, trace: bool) -> Core {
        let agent = Agent::new(&swarm, index);
        let (d, m) = (swarm.system.dim(), swarm.system.inputs());
        let blank = Sample {
            state: DVector::zeros(d),
            comp: DVector::zeros(m),
        };
        let k = swarm.neighbours[index].len();
        let trace = trace.then(|| AgentTrace::with_capacity(&swarm, index, swarm.steps + 1));
        Core {
            own: agent.sample(),
            agent,
            nbr: vec![blank; k],
            held: vec![false; k],
            targets: BTreeMap::new(),
            epoch: None,
            events: Vec::new(),
            trace,
            steps_done: 0,
            index,
            swarm,
        }
    }

    /// 1-based id.
    pub fn id(&self) -> usize {
        self.index + 1
    }

    pub fn role(&self) -> Role {
        self.agent.role()
    }

    /// 1-based ids of the neighbours, in neighbour order.
    pub fn neighbour_ids(&self) -> Vec<usize> {
        self.swarm.neighbours[self.index]
            .iter()
            .map(|nb| nb.index + 1)
            .collect()
    }

    /// Stores the target of `epoch`, valid from `from_instant` on (leaders only).
    pub fn hold_target(
        &mut self,
        epoch: u32,
        from_instant: u64,
        target: &[f64],
    ) -> Result<(), AgentError> {
        if self.role() != Role::Leader {
            return Err(AgentError::Protocol(format!(
                "agent {} is a follower but was sent a target",
                self.id()
            )));
        }
        let d = self.swarm.system.dim();
        if target.len() != d {
            return Err(AgentError::Target(format!(
                "epoch {epoch}: {} components, expected {d}",
                target.len()
            )));
        }
        self.targets.insert(
            epoch,
            Target {
                from_instant,
                p: DVector::from_column_slice(target),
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
        let target = self
            .targets
            .get(&epoch)
            .ok_or_else(|| AgentError::Target(format!("no target received for epoch {epoch}")))?
            .p
            .clone();
        self.epoch = Some(epoch);
        if self.agent.target() == Some(&target) {
            return Ok(false);
        }
        self.agent
            .set_target(&target)
            .map_err(|e| AgentError::Target(format!("epoch {epoch}: {e}")))?;
        Ok(true)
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
        self.own = self.agent.sample();
        self.own.clone()
    }

    /// Stores neighbour `pos`'s newest sample.
    pub fn hold(&mut self, pos: usize, sample: Sample) {
        if let (Some(slot), Some(h)) = (self.nbr.get_mut(pos), self.held.get_mut(pos)) {
            *slot = sample;
            *h = true;
        }
    }

    /// Whether every neighbour's initial sample is held.
    pub fn holds_all(&self) -> bool {
        self.held.iter().all(|&h| h)
    }

    /// Steps (a) and (b) of instant k: evaluates the trigger with the samples
    /// broadcast before tₖ; on an event (or when `forced`), the new sample is the
    /// broadcast. Records the trace row of tₖ. Returns the sample to publish, if any.
    pub fn decide(&mut self, k: u64, forced: bool) -> Option<Sample> {
        let t = k as f64 * self.swarm.dt;
        let nbrs: Vec<&Sample> = self.nbr.iter().collect();
        let f = self.agent.trigger_value(t, &self.own, &nbrs);
        let triggered = f > 0.0 || forced;
        if let Some(trace) = &mut self.trace {
            trace.record(&self.agent, triggered);
        }
        if triggered {
            self.own = self.agent.sample();
            self.events.push(k);
            Some(self.own.clone())
        } else {
            None
        }
    }

    /// Step (c) of the current instant: one Euler step with the samples held now.
    pub fn advance(&mut self) {
        let nbrs: Vec<&Sample> = self.nbr.iter().collect();
        self.agent.advance(self.swarm.dt, &self.own, &nbrs);
        self.steps_done += 1;
    }

    /// Records the final row of the trace (the state after the last instant).
    pub fn record_final(&mut self) {
        if let Some(trace) = &mut self.trace {
            trace.record(&self.agent, false);
        }
    }

    pub fn trace(&self) -> Option<&AgentTrace> {
        self.trace.as_ref()
    }

    /// The final status sent to the coordinator; `wire` fills the wire figures.
    pub fn final_status(&self, wire: WireFigures) -> FinalStatus {
        FinalStatus {
            pid: std::process::id(),
            event_steps: self.events.clone(),
            bytes_sent: wire.bytes_sent,
            dropped_samples: wire.dropped_samples,
            p_final: self.agent.p().iter().copied().collect(),
            adaptive: self.agent.adaptive(),
            steps_done: self.steps_done,
            tick_overruns: wire.tick_overruns,
            latency_p50_us: wire.latency_p50_us,
            latency_p99_us: wire.latency_p99_us,
        }
    }
}

/// What the agent measured on the wire, for its final status.
#[derive(Debug, Clone, Default)]
pub(crate) struct WireFigures {
    pub bytes_sent: u64,
    pub dropped_samples: u64,
    pub tick_overruns: Option<u64>,
    pub latency_p50_us: Option<f64>,
    pub latency_p99_us: Option<f64>,
}
