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
//!
//! The reference knows no scenario file: it runs the agents' slices (what the
//! coordinator would send each agent process) on a [`Schedule`] of leader targets,
//! both made by the scenario loader (`design`).

use nalgebra::DVector;
use wire::link::LinkStats;
use wire::{Adaptive, AgentSlice, Extras};

use crate::law::{Diverged, Sample};
use crate::node::Node;
use crate::slice::BuildError;

/// From instant `start_step` on, these leaders (0-based) hold these targets p*ᵢ with
/// their compensations vᵢ (Remark 3).
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    pub start_step: usize,
    pub targets: Vec<(usize, DVector<f64>, DVector<f64>)>,
}

/// The leaders' targets over a run of `steps` instants: the first segment starts at
/// instant 0, the others are target switches.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    pub steps: usize,
    pub segments: Vec<Segment>,
}

/// What a run knows of one agent at its end, whatever the mode.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentOutcome {
    /// Instants k of the agent's events.
    pub events: Vec<u64>,
    /// pᵢ(T).
    pub p_final: DVector<f64>,
    pub adaptive: Adaptive,
    /// What each incoming link did (neighbour ascending).
    pub links: Vec<LinkStats>,
    /// What the plant reports of itself (named figures; empty on the linear plant).
    pub plant_extras: Extras,
}

/// Why an instant of the reference could not be run.
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    #[error(transparent)]
    Diverged(#[from] Diverged),
}

/// The reference simulation of one plan: a list of nodes, the broadcasts delivered
/// between them in memory.
pub struct Reference {
    schedule: Schedule,
    dt: f64,
    pub nodes: Vec<Node>,
    /// For every agent i: (j, position of i among j's neighbours), j ascending.
    fanout: Vec<Vec<(usize, usize)>>,
    /// The next instant to run.
    pub k: usize,
    triggered: Vec<bool>,
    /// Every agent's initial broadcast (index i: agent i + 1).
    initial: Vec<Sample>,
    /// The broadcasts of the last [`Reference::decide`]: (agent index, sample).
    sent: Vec<(usize, Sample)>,
}

impl Reference {
    /// Nodes at their initial states, built from their slices as the agent processes
    /// build theirs, leaders holding the first segment's targets, and every initial
    /// sample delivered.
    pub fn new(slices: &[AgentSlice], schedule: Schedule) -> Result<Reference, BuildError> {
        let mut nodes = slices
            .iter()
            .map(Node::new)
            .collect::<Result<Vec<_>, _>>()?;
        let dt = slices.first().map_or(1.0, |s| s.dt);
        if let Some(first) = schedule.segments.first() {
            for (i, target, v) in &first.targets {
                nodes[*i].set_target(target, v);
            }
        }
        let fanout: Vec<Vec<(usize, usize)>> = slices
            .iter()
            .enumerate()
            .map(|(i, s)| {
                s.neighbours
                    .iter()
                    .filter_map(|nb| {
                        let j = nb.id as usize - 1;
                        nodes[j].position_of(i + 1).map(|pos| (j, pos))
                    })
                    .collect()
            })
            .collect();
        let n = slices.len();
        let mut sim = Reference {
            schedule,
            dt,
            nodes,
            fanout,
            k: 0,
            triggered: vec![false; n],
            initial: Vec::with_capacity(n),
            sent: Vec::new(),
        };
        for i in 0..n {
            let s = sim.nodes[i].initial_sample();
            for &(j, pos) in &sim.fanout[i] {
                sim.nodes[j].hold_initial(pos, s.clone());
            }
            sim.initial.push(s);
        }
        Ok(sim)
    }

    /// Agent i's event broadcast of instant k, through the channel model of each link.
    fn deliver(&mut self, i: usize, k: u64, s: &Sample) {
        for &(j, pos) in &self.fanout[i] {
            self.nodes[j].receive(pos, k, s.clone());
        }
    }

    pub fn done(&self) -> bool {
        self.k >= self.schedule.steps
    }

    /// Runs instant tₖ: (a), (b), (c). Returns which agents triggered.
    pub fn step(&mut self) -> Result<&[bool], StepError> {
        self.decide();
        self.advance()?;
        Ok(&self.triggered)
    }

    /// Steps (a) and (b) of instant tₖ: switch targets if a segment starts, evaluate
    /// every trigger with the samples broadcast before tₖ, then deliver the
    /// broadcasts. The agents' states are untouched, so a caller can record them with
    /// the event flags.
    pub fn decide(&mut self) -> &[bool] {
        let k = self.k;
        let mut forced = Vec::new();
        if k > 0 {
            if let Some(seg) = self.schedule.segments.iter().find(|s| s.start_step == k) {
                for (i, target, v) in &seg.targets {
                    if self.nodes[*i].set_target(target, v) {
                        forced.push(*i);
                    }
                }
            }
        }
        // (a) with the samples broadcast before tₖ, (b) the broadcasts.
        let mut sent = std::mem::take(&mut self.sent);
        sent.clear();
        for i in 0..self.nodes.len() {
            let s = self.nodes[i].decide(k as u64, forced.contains(&i));
            self.triggered[i] = s.is_some();
            if let Some(s) = s {
                sent.push((i, s));
            }
        }
        for (i, s) in &sent {
            self.deliver(*i, k as u64, s);
        }
        self.sent = sent;
        &self.triggered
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

    /// Every agent's initial broadcast at t₀ (index i: agent i + 1), as its process
    /// publishes it.
    pub fn initial_broadcasts(&self) -> &[Sample] {
        &self.initial
    }

    /// The broadcasts of the last [`Reference::decide`] (agent index, sample), in
    /// index order: what the agents' processes publish at that instant.
    pub fn broadcasts(&self) -> &[(usize, Sample)] {
        &self.sent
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
                plant_extras: n.agent().plant_extras(n.steps_done(), self.dt),
            })
            .collect()
    }
}
