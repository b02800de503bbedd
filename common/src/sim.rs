//! The in-process reference run: every agent of a swarm in one loop, on the control
//! core, with the step semantics every mode of the project shares.
//!
//! Instants tₖ = k·dt, k = 0 … N−1. At t₀ every agent has broadcast its initial
//! sample (not an event). At each tₖ: (a) every agent evaluates its triggering
//! function with its current state and the samples broadcast before tₖ; (b) every
//! agent whose function is > 0 broadcasts a new sample (one event); a leader whose
//! target switches at tₖ (a maneuver) broadcasts too, since its vᵢ changed;
//! (c) every agent takes one forward-Euler step with the samples including those of
//! tₖ. The agent process does exactly the same with samples that came over Zenoh.

use crate::config::{Plan, Role, Swarm};
use crate::control::{Agent, Sample};
use crate::design::CompensationError;
use crate::report::AgentOutcome;

/// A target that a leader could not accept (cannot happen with a validated
/// `Swarm`, whose targets were all checked).
#[derive(Debug, thiserror::Error)]
#[error("leader {leader}: {source}")]
pub struct TargetError {
    /// 1-based leader id.
    pub leader: usize,
    #[source]
    pub source: CompensationError,
}

/// Gives every leader the target of `scenario`; returns the leaders whose target changed.
pub fn apply_targets(
    swarm: &Swarm,
    agents: &mut [Agent],
    scenario: usize,
) -> Result<Vec<usize>, TargetError> {
    let mut changed = Vec::new();
    for i in swarm.leaders() {
        let target = &swarm.scenarios[scenario].targets[i];
        if agents[i].target() != Some(target) {
            agents[i].set_target(target).map_err(|source| TargetError {
                leader: i + 1,
                source,
            })?;
            changed.push(i);
        }
    }
    Ok(changed)
}

/// The reference simulation of one plan.
pub struct Reference<'a> {
    swarm: &'a Swarm,
    plan: &'a Plan,
    pub agents: Vec<Agent>,
    /// Last broadcast sample of every agent.
    pub last: Vec<Sample>,
    /// Instants k of every agent's events.
    pub events: Vec<Vec<u64>>,
    /// The next instant to run.
    pub k: usize,
    triggered: Vec<bool>,
}

impl<'a> Reference<'a> {
    /// Agents at their initial states, leaders holding the first segment's targets,
    /// and every initial sample broadcast.
    pub fn new(swarm: &'a Swarm, plan: &'a Plan) -> Result<Self, TargetError> {
        let mut agents: Vec<Agent> = (0..swarm.n).map(|i| Agent::new(swarm, i)).collect();
        apply_targets(swarm, &mut agents, plan.segments[0].scenario)?;
        let last = agents.iter().map(Agent::sample).collect();
        Ok(Reference {
            swarm,
            plan,
            agents,
            last,
            events: vec![Vec::new(); swarm.n],
            k: 0,
            triggered: vec![false; swarm.n],
        })
    }

    pub fn done(&self) -> bool {
        self.k >= self.plan.steps
    }

    /// Runs instant tₖ: (a), (b), (c). Returns which agents triggered.
    pub fn step(&mut self) -> Result<&[bool], TargetError> {
        self.decide()?;
        self.advance();
        Ok(&self.triggered)
    }

    /// Steps (a) and (b) of instant tₖ: switch targets if a segment starts, evaluate
    /// every trigger with the samples broadcast before tₖ, broadcast. The agents'
    /// states are untouched, so a caller can record them with the event flags.
    pub fn decide(&mut self) -> Result<&[bool], TargetError> {
        let k = self.k;
        let t = k as f64 * self.swarm.dt;
        let mut forced = Vec::new();
        if k > 0 {
            if let Some(seg) = self.plan.switch_at(k) {
                forced = apply_targets(self.swarm, &mut self.agents, seg.scenario)?;
            }
        }
        // (a) with the samples broadcast before tₖ.
        for i in 0..self.swarm.n {
            let nbrs = neighbour_samples(self.swarm, &self.last, i);
            let f = self.agents[i].trigger_value(t, &self.last[i], &nbrs);
            self.triggered[i] = f > 0.0 || forced.contains(&i);
        }
        // (b) broadcast.
        for i in 0..self.swarm.n {
            if self.triggered[i] {
                self.last[i] = self.agents[i].sample();
                self.events[i].push(k as u64);
            }
        }
        Ok(&self.triggered)
    }

    /// Step (c) of instant tₖ: one Euler step of every agent with the samples
    /// including those of tₖ; then moves on to tₖ₊₁.
    pub fn advance(&mut self) {
        for i in 0..self.swarm.n {
            let nbrs = neighbour_samples(self.swarm, &self.last, i);
            self.agents[i].advance(self.swarm.dt, &self.last[i], &nbrs);
        }
        self.k += 1;
    }

    /// The final outcome of every agent (call when `done()`).
    pub fn outcomes(&self) -> Vec<AgentOutcome> {
        self.agents
            .iter()
            .zip(&self.events)
            .map(|(a, ev)| AgentOutcome {
                events: ev.clone(),
                p_final: a.p().clone(),
                adaptive: a.adaptive(),
            })
            .collect()
    }
}

/// Agent i's neighbours' last samples, in ascending neighbour id.
pub fn neighbour_samples<'s>(swarm: &Swarm, last: &'s [Sample], i: usize) -> Vec<&'s Sample> {
    swarm.neighbours[i]
        .iter()
        .map(|nb| &last[nb.index])
        .collect()
}

/// Number of leaders and followers.
pub fn role_counts(swarm: &Swarm) -> (usize, usize) {
    let l = swarm.roles.iter().filter(|r| **r == Role::Leader).count();
    (l, swarm.n - l)
}
