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
//! 2. the caller delivers this instant's neighbour broadcasts with [`Node::receive`]
//!    (the initial broadcasts at t₀ with [`Node::hold_initial`]);
//! 3. [`Node::advance`]: the samples the channel model delayed to this instant are
//!    held, then one forward-Euler step with the samples including those of tₖ.
//!
//! The channel model ([`crate::channel`]) acts in `receive`: a sample may be lost,
//! held at once, or held from a later instant on (real time: [`Node::receive_at`]
//! and [`Node::release_due`], with times in ns given by the caller).

use nalgebra::DVector;
use wire::link::LinkStats;
use wire::{AgentSlice, Role};

use crate::channel::{Inbound, Slot};
use crate::law::{Agent, Diverged, Sample};
use crate::slice::BuildError;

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
    /// The incoming links under the channel model.
    inbound: Inbound,
    /// Delayed samples released this instant (reused).
    released: Vec<(usize, Sample)>,
    /// Instants of this agent's events.
    events: Vec<u64>,
    /// Instants completed (Euler steps taken).
    steps_done: u64,
    /// The instant of the last `decide` (the one `advance` completes).
    current: u64,
}

impl Node {
    /// The node of a checked slice, at its initial state, holding no neighbour sample;
    /// `Err` if the slice names an unknown rule or plant, or a bad parameter.
    pub fn new(slice: &AgentSlice) -> Result<Node, BuildError> {
        let agent = Agent::new(slice)?;
        let (d, m) = (slice.dim(), slice.inputs());
        let blank = Sample {
            state: DVector::zeros(d),
            comp: DVector::zeros(m),
        };
        let k = slice.neighbours.len();
        let from: Vec<u32> = slice.neighbours.iter().map(|nb| nb.id).collect();
        Ok(Node {
            inbound: Inbound::new(slice.id, &from, &slice.net),
            released: Vec::new(),
            own: agent.sample(),
            agent,
            dt: slice.dt,
            ids: slice.neighbours.iter().map(|nb| nb.id as usize).collect(),
            nbr: vec![blank; k],
            held: vec![false; k],
            events: Vec::new(),
            steps_done: 0,
            current: 0,
        })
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

    /// Stores neighbour `pos`'s initial broadcast (t₀; not subject to the channel).
    pub fn hold_initial(&mut self, pos: usize, sample: Sample) {
        self.inbound.note_held(pos, (0, false));
        self.hold(pos, sample);
    }

    fn hold(&mut self, pos: usize, sample: Sample) {
        if let (Some(slot), Some(h)) = (self.nbr.get_mut(pos), self.held.get_mut(pos)) {
            *slot = sample;
            *h = true;
        }
    }

    /// Neighbour `pos`'s event broadcast of instant `k`, delivered in instant `k`
    /// (simulate, lockstep): held now, later, or lost, as the channel model says.
    pub fn receive(&mut self, pos: usize, k: u64, sample: Sample) {
        if let Some(s) = self.inbound.offer(pos, k, sample, k, false) {
            self.hold(pos, s);
        }
    }

    /// Neighbour `pos`'s event broadcast of its instant `k`, arrived at `now_ns`
    /// (real time): held now, from `now_ns` + its delay on, or lost.
    pub fn receive_at(&mut self, pos: usize, k: u64, sample: Sample, now_ns: u64) {
        if let Some(s) = self.inbound.offer(pos, k, sample, now_ns, true) {
            self.hold(pos, s);
        }
    }

    /// Holds the delayed samples due by `now` (an instant, or ns in real time).
    pub fn release_due(&mut self, now: u64) {
        let mut released = std::mem::take(&mut self.released);
        self.inbound.due(now, &mut released);
        for (pos, s) in released.drain(..) {
            self.hold(pos, s);
        }
        self.released = released;
    }

    /// A restarted agent's node carries on at instant `k`: from its predecessor's last
    /// broadcast `own` (if any), holding `held` — (position, slot of the sample,
    /// sample) of its neighbours' latest — with its events so far. The next
    /// [`Node::decide`] is instant `k`.
    pub fn resume(
        &mut self,
        k: u64,
        own: Option<Sample>,
        held: Vec<(usize, Slot, Sample)>,
        events: Vec<u64>,
    ) {
        if let Some(own) = own {
            self.agent.resume_from(&own);
        }
        self.own = self.agent.sample();
        for (pos, slot, s) in held {
            self.inbound.note_held(pos, slot);
            self.hold(pos, s);
        }
        self.events = events;
        self.steps_done = k;
        self.current = k;
    }

    /// What each incoming link delivered, dropped, delayed and superseded.
    pub fn link_stats(&self) -> Vec<LinkStats> {
        self.inbound.stats()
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

    /// Step (c): holds the samples delayed to this instant, then one Euler step with
    /// the samples held now. `Err` when the step left a quantity non-finite: the run
    /// has diverged and must stop (the node is then not to be stepped again).
    pub fn advance(&mut self) -> Result<(), Diverged> {
        self.release_due(self.steps_done);
        let nbrs: Vec<&Sample> = self.nbr.iter().collect();
        let t = self.current as f64 * self.dt;
        let stepped = self.agent.advance(t, self.dt, &self.own, &nbrs);
        self.steps_done += 1;
        stepped.map_err(|quantity| Diverged {
            agent: self.id(),
            instant: self.current,
            time_s: t,
            quantity,
        })
    }

    /// An external plant's measurement (see [`Agent::measure`]), taken before
    /// [`Node::decide`]; at t₀, before [`Node::initial_sample`], it is the vehicle's
    /// initial state. `Err`: refused, nothing applied.
    pub fn measure(&mut self, values: &[f64]) -> Result<(), String> {
        self.agent.measure(values)
    }

    /// The measurement's length if the plant is external.
    pub fn measurement_len(&self) -> Option<usize> {
        self.agent.measurement_len()
    }

    /// The input of the last [`Node::advance`], for an external plant.
    pub fn plant_input(&self) -> Option<&DVector<f64>> {
        self.agent.plant_input()
    }

    /// Instants of the events so far.
    pub fn events(&self) -> &[u64] {
        &self.events
    }

    pub fn steps_done(&self) -> u64 {
        self.steps_done
    }
}
