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
use crate::control::Diverged;
use crate::design::CompensationError;
use crate::node::Node;
use crate::report::AgentOutcome;
use crate::slice::AgentSlice;

/// Why an instant of the reference could not be run.
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    #[error(transparent)]
    Target(#[from] TargetError),
    #[error(transparent)]
    Diverged(#[from] Diverged),
}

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

/// Gives every leader the target of `scenario` with its compensation vᵢ (Remark 3);
/// returns the leaders whose target changed.
pub fn apply_targets(
    swarm: &Swarm,
    nodes: &mut [Node],
    scenario: usize,
) -> Result<Vec<usize>, TargetError> {
    let mut changed = Vec::new();
    for i in swarm.leaders() {
        let target = &swarm.scenarios[scenario].targets[i];
        if nodes[i].target() != Some(target) {
            let v = leader_compensation(swarm, scenario, i)?;
            nodes[i].set_target(target, &v);
            changed.push(i);
        }
    }
    Ok(changed)
}

/// vᵢ of leader `i` (0-based) for the target of `scenario` (Remark 3): what the
/// coordinator sends a leader process with its target.
pub fn leader_compensation(
    swarm: &Swarm,
    scenario: usize,
    i: usize,
) -> Result<nalgebra::DVector<f64>, TargetError> {
    swarm
        .system
        .compensation
        .v_for(&swarm.scenarios[scenario].targets[i])
        .map_err(|source| TargetError {
            leader: i + 1,
            source,
        })
}

/// The reference simulation of one plan: a list of nodes, the broadcasts delivered
/// between them in memory.
pub struct Reference<'a> {
    swarm: &'a Swarm,
    plan: &'a Plan,
    pub nodes: Vec<Node>,
    /// For every agent i: (j, position of i among j's neighbours), j ascending.
    fanout: Vec<Vec<(usize, usize)>>,
    /// The next instant to run.
    pub k: usize,
    triggered: Vec<bool>,
}

impl<'a> Reference<'a> {
    /// Nodes at their initial states (built from their slices, as the agent processes
    /// build theirs), leaders holding the first segment's targets, and every initial
    /// sample delivered.
    pub fn new(swarm: &'a Swarm, plan: &'a Plan) -> Result<Self, TargetError> {
        let mut nodes: Vec<Node> = (0..swarm.n)
            .map(|i| Node::new(&AgentSlice::of(swarm, i)))
            .collect();
        apply_targets(swarm, &mut nodes, plan.segments[0].scenario)?;
        let fanout: Vec<Vec<(usize, usize)>> = (0..swarm.n)
            .map(|i| {
                swarm.neighbours[i]
                    .iter()
                    .filter_map(|nb| {
                        let j = nb.index;
                        nodes[j].position_of(i + 1).map(|pos| (j, pos))
                    })
                    .collect()
            })
            .collect();
        let mut sim = Reference {
            swarm,
            plan,
            nodes,
            fanout,
            k: 0,
            triggered: vec![false; swarm.n],
        };
        for i in 0..swarm.n {
            let s = sim.nodes[i].initial_sample();
            for &(j, pos) in &sim.fanout[i] {
                sim.nodes[j].hold_initial(pos, s.clone());
            }
        }
        Ok(sim)
    }

    /// Agent i's event broadcast of instant k, through the channel model of each link.
    fn deliver(&mut self, i: usize, k: u64, s: &crate::control::Sample) {
        for &(j, pos) in &self.fanout[i] {
            self.nodes[j].receive(pos, k, s.clone());
        }
    }

    pub fn done(&self) -> bool {
        self.k >= self.plan.steps
    }

    /// Runs instant tₖ: (a), (b), (c). Returns which agents triggered.
    pub fn step(&mut self) -> Result<&[bool], StepError> {
        self.decide()?;
        self.advance()?;
        Ok(&self.triggered)
    }

    /// Steps (a) and (b) of instant tₖ: switch targets if a segment starts, evaluate
    /// every trigger with the samples broadcast before tₖ, then deliver the
    /// broadcasts. The agents' states are untouched, so a caller can record them with
    /// the event flags.
    pub fn decide(&mut self) -> Result<&[bool], TargetError> {
        let k = self.k;
        let mut forced = Vec::new();
        if k > 0 {
            if let Some(seg) = self.plan.switch_at(k) {
                forced = apply_targets(self.swarm, &mut self.nodes, seg.scenario)?;
            }
        }
        // (a) with the samples broadcast before tₖ, (b) the broadcasts.
        let mut sent = Vec::new();
        for i in 0..self.swarm.n {
            let s = self.nodes[i].decide(k as u64, forced.contains(&i));
            self.triggered[i] = s.is_some();
            if let Some(s) = s {
                sent.push((i, s));
            }
        }
        for (i, s) in &sent {
            self.deliver(*i, k as u64, s);
        }
        Ok(&self.triggered)
    }

    /// Step (c) of instant tₖ: one Euler step of every agent with the samples
    /// including those of tₖ; then moves on to tₖ₊₁. `Err` names the first agent (in
    /// id order) whose step diverged; the run must stop there.
    pub fn advance(&mut self) -> Result<(), Diverged> {
        let mut first = Ok(());
        for node in &mut self.nodes {
            let stepped = node.advance();
            if first.is_ok() {
                first = stepped;
            }
        }
        self.k += 1;
        first
    }

    /// Instants of agent i's events so far.
    pub fn events(&self, i: usize) -> &[u64] {
        self.nodes[i].events()
    }

    /// The final outcome of every agent (call when `done()`).
    pub fn outcomes(&self) -> Vec<AgentOutcome> {
        self.nodes
            .iter()
            .map(|n| AgentOutcome {
                events: n.events().to_vec(),
                p_final: n.agent().p().clone(),
                adaptive: n.agent().adaptive(),
                links: n.link_stats(),
                vehicle: n.agent().vehicle(),
            })
            .collect()
    }
}

/// Number of leaders and followers.
pub fn role_counts(swarm: &Swarm) -> (usize, usize) {
    let l = swarm.roles.iter().filter(|r| **r == Role::Leader).count();
    (l, swarm.n - l)
}
