//! One agent as a self-contained node: its control-core [`Agent`], its own last
//! broadcast, the last sample it holds from each neighbour, and its events.
//!
//! Why this exists: the in-process reference (`sim::Reference`, a list of nodes) and
//! the agent process (one node fed by Zenoh) step this very type, so "lockstep equals
//! `simulate` to the bit" holds by construction. A node knows only its own
//! [`AgentSlice`]: its memory grows with its degree, not with the swarm.
//!
//! One instant tₖ, as every mode runs it:
//! 1. [`Node::decide`]: the agent's triggering rule with the samples broadcast
//!    before tₖ; on an event (or a forced broadcast) the new sample is returned, to
//!    be delivered to the neighbours;
//! 2. the caller delivers this instant's neighbour broadcasts with [`Node::hold`];
//! 3. [`Node::advance`]: one forward-Euler step with the samples including those of tₖ.

use nalgebra::DVector;

use crate::config::Role;
use crate::control::{Agent, Sample};
use crate::slice::AgentSlice;

/// One agent and the samples it holds.
#[derive(Debug, Clone)]
pub struct Node {
    agent: Agent,
    dt: f64,
    /// 1-based ids of the neighbours, ascending (the order of `nbr`).
    ids: Vec<usize>,
    /// The agent's own last broadcast.
    own: Sample,
    /// Neighbours' last samples, in the order of `ids`.
    nbr: Vec<Sample>,
    /// Whether `nbr[pos]` has been received at all (the initial sample).
    held: Vec<bool>,
    /// Instants of this agent's events.
    events: Vec<u64>,
    /// Instants completed (Euler steps taken).
    steps_done: u64,
    /// The instant of the last `decide` (the one `advance` completes).
    current: u64,
}

impl Node {
    /// The node of a checked slice, at its initial state, holding no neighbour sample.
    pub fn new(slice: &AgentSlice) -> Node {
        let agent = Agent::new(slice);
        let (d, m) = (slice.dim(), slice.inputs());
        let blank = Sample {
            state: DVector::zeros(d),
            comp: DVector::zeros(m),
        };
        let k = slice.neighbours.len();
        Node {
            own: agent.sample(),
            agent,
            dt: slice.dt,
            ids: slice.neighbours.iter().map(|nb| nb.id as usize).collect(),
            nbr: vec![blank; k],
            held: vec![false; k],
            events: Vec::new(),
            steps_done: 0,
            current: 0,
        }
    }

    /// 1-based id.
    pub fn id(&self) -> usize {
        self.agent.spec.index + 1
    }

    pub fn role(&self) -> Role {
        self.agent.role()
    }

    /// The control-core agent (states, adaptive parameters), for traces and reports.
    pub fn agent(&self) -> &Agent {
        &self.agent
    }

    /// 1-based ids of the neighbours, ascending.
    pub fn neighbour_ids(&self) -> &[usize] {
        &self.ids
    }

    /// Position of neighbour `id` (1-based) in [`Node::neighbour_ids`].
    pub fn position_of(&self, id: usize) -> Option<usize> {
        self.ids.binary_search(&id).ok()
    }

    /// A leader's target p*ᵢ and compensation vᵢ. Returns whether the target changed
    /// (a change after t₀ forces a broadcast, since vᵢ changed). Followers: false.
    pub fn set_target(&mut self, target: &DVector<f64>, v: &DVector<f64>) -> bool {
        if self.role() != Role::Leader || self.agent.target() == Some(target) {
            return false;
        }
        self.agent.set_target(target, v);
        true
    }

    /// The leader's current target.
    pub fn target(&self) -> Option<&DVector<f64>> {
        self.agent.target()
    }

    /// The initial broadcast at t₀ (not an event); a leader holds its first target.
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

    /// Steps (a) and (b) of instant k: the trigger with the samples broadcast before
    /// tₖ; on an event (or when `forced`), the new sample is the broadcast, returned.
    /// The agent's states are untouched.
    pub fn decide(&mut self, k: u64, forced: bool) -> Option<Sample> {
        let t = k as f64 * self.dt;
        self.current = k;
        let nbrs: Vec<&Sample> = self.nbr.iter().collect();
        if self.agent.fires(k, t, &self.own, &nbrs) || forced {
            self.own = self.agent.sample();
            self.events.push(k);
            Some(self.own.clone())
        } else {
            None
        }
    }

    /// Step (c): one Euler step with the samples held now.
    pub fn advance(&mut self) {
        let nbrs: Vec<&Sample> = self.nbr.iter().collect();
        let t = self.current as f64 * self.dt;
        self.agent.advance(t, self.dt, &self.own, &nbrs);
        self.steps_done += 1;
    }

    /// Instants of the events so far.
    pub fn events(&self) -> &[u64] {
        &self.events
    }

    pub fn steps_done(&self) -> u64 {
        self.steps_done
    }
}
