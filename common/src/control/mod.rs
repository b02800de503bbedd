//! The control core: one agent's dynamics, controller, adaptive laws and triggering
//! function, advanced one instant at a time.
//!
//! No clock, no async, no network: the caller passes the time, the agent's own last
//! broadcast sample and its neighbours' last samples (in ascending neighbour id, the
//! order of `Swarm::neighbours`). The in-process simulator and the agent process
//! call exactly these functions, so both give the same bits.
//!
//! One instant tₖ, as every mode of the project runs it:
//! 1. [`Agent::fires`]: the agent's triggering rule ([`trigger`]), by default the
//!    paper's `trigger_value > 0` with the samples broadcast before tₖ, is an event;
//! 2. on an event, [`Agent::sample`] is the new broadcast;
//! 3. [`Agent::advance`] with the samples including those of tₖ: one forward-Euler
//!    step of every state of the agent, the true state pᵢ through its plant
//!    (`crate::plant`: linear (1), or the unicycle (56) in its own coordinates).

mod finite;
mod follower;
mod leader;
pub(crate) mod linalg;
pub mod trigger;

use nalgebra::DVector;

use crate::config::{Neighbour, Role, Scheme, TriggerParams};
use crate::plant::Plant;
use crate::slice::AgentSlice;

pub use finite::{Diverged, Quantity};
pub use follower::FollowerState;
pub use leader::LeaderState;
pub use trigger::{Trigger, TriggerRule};

/// What an agent broadcasts at its events.
///
/// `state` is p̂ᵢ (state-based) or ẑᵢ (output-based), length d; `comp` is the
/// leader's compensation vᵢ or the follower's estimate ŷᵢ, length m.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub state: DVector<f64>,
    pub comp: DVector<f64>,
}

/// The constant part of an agent: its matrices, gains and neighbours.
#[derive(Debug, Clone)]
pub struct AgentSpec {
    /// 0-based index (the paper's id minus one).
    pub index: usize,
    pub role: Role,
    pub scheme: Scheme,
    pub neighbours: Vec<Neighbour>,
    pub trigger: TriggerParams,
    pub a: nalgebra::DMatrix<f64>,
    pub b: nalgebra::DMatrix<f64>,
    pub k_gain: nalgebra::DMatrix<f64>,
    /// C and F of the observer (output-based scheme only).
    pub c: Option<nalgebra::DMatrix<f64>>,
    pub f_gain: Option<nalgebra::DMatrix<f64>>,
}

impl AgentSpec {
    pub fn dim(&self) -> usize {
        self.a.nrows()
    }
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }
}

/// The evolving part of an agent.
#[derive(Debug, Clone)]
pub enum AgentState {
    Leader(LeaderState),
    Follower(FollowerState),
}

/// One agent of the swarm, advanced by the caller one instant at a time.
#[derive(Debug, Clone)]
pub struct Agent {
    pub spec: AgentSpec,
    pub state: AgentState,
    /// The true plant pᵢ follows (`crate::plant`): linear (1) or the unicycle (56).
    pub plant: Plant,
    /// The triggering rule and its internal variable.
    pub trigger: Trigger,
}

impl Agent {
    /// The agent of `slice`, at its initial state (the slice must have passed
    /// [`AgentSlice::check`]). A leader starts without a target: call
    /// [`Agent::set_target`] before the first instant.
    pub fn new(slice: &AgentSlice) -> Agent {
        let spec = AgentSpec {
            index: slice.index(),
            role: slice.role,
            scheme: slice.scheme,
            neighbours: slice.core_neighbours(),
            trigger: slice.trigger(),
            a: slice.a.to_matrix(),
            b: slice.b.to_matrix(),
            k_gain: slice.k_gain.to_matrix(),
            c: slice.c.as_ref().map(|c| c.to_matrix()),
            f_gain: slice.f_gain.as_ref().map(|f| f.to_matrix()),
        };
        let m = slice.inputs();
        let (plant, p0) = Plant::new(&slice.plant, &spec.a, &spec.b, slice.p0());
        let state = match spec.role {
            Role::Leader => AgentState::Leader(LeaderState::new(p0, slice.z0(), slice.gamma0, m)),
            Role::Follower => AgentState::Follower(FollowerState::new(
                p0,
                slice.z0(),
                DVector::zeros(m),
                &slice.adaptive(),
            )),
        };
        Agent {
            spec,
            state,
            plant,
            trigger: Trigger::new(slice.rule),
        }
    }

    pub fn role(&self) -> Role {
        self.spec.role
    }

    /// Gives a leader its target p*ᵢ and its compensation vᵢ, which satisfies
    /// (A+BK)p*ᵢ + Bvᵢ = 0 (Remark 3; computed once by whoever holds the design, see
    /// `design::Compensation::v_for`). Followers ignore targets: they learn the
    /// formation from their neighbours.
    pub fn set_target(&mut self, target: &DVector<f64>, v: &DVector<f64>) {
        if let AgentState::Leader(l) = &mut self.state {
            l.v = v.clone();
            l.target = Some(target.clone());
        }
    }

    /// Carries on from `last`, the last sample this agent broadcast before its
    /// process was restarted: pᵢ (or zᵢ, output-based, which then also stands for the
    /// unknown pᵢ) and a follower's ŷᵢ come from it; the adaptive parameters start
    /// again from their initial values (they are not on the wire).
    pub fn resume_from(&mut self, last: &Sample) {
        let scheme = self.spec.scheme;
        let (p, z) = match &mut self.state {
            AgentState::Leader(l) => (&mut l.p, &mut l.z),
            AgentState::Follower(f) => {
                f.y = last.comp.clone();
                (&mut f.p, &mut f.z)
            }
        };
        *p = last.state.clone();
        if scheme == Scheme::Output {
            *z = last.state.clone();
        }
        self.plant.reset_to(p);
    }

    /// The leader's current target, if it is a leader with one.
    pub fn target(&self) -> Option<&DVector<f64>> {
        match &self.state {
            AgentState::Leader(l) => l.target.as_ref(),
            AgentState::Follower(_) => None,
        }
    }

    /// The true state pᵢ.
    pub fn p(&self) -> &DVector<f64> {
        match &self.state {
            AgentState::Leader(l) => &l.p,
            AgentState::Follower(f) => &f.p,
        }
    }

    /// The observer state zᵢ (equal to its initial value in the state-based scheme).
    pub fn z(&self) -> &DVector<f64> {
        match &self.state {
            AgentState::Leader(l) => &l.z,
            AgentState::Follower(f) => &f.z,
        }
    }

    /// What this agent would broadcast now: (pᵢ or zᵢ, vᵢ or yᵢ).
    pub fn sample(&self) -> Sample {
        let measured = match self.spec.scheme {
            Scheme::State => self.p(),
            Scheme::Output => self.z(),
        };
        let comp = match &self.state {
            AgentState::Leader(l) => &l.v,
            AgentState::Follower(f) => &f.y,
        };
        Sample {
            state: measured.clone(),
            comp: comp.clone(),
        }
    }

    /// The triggering function fᵢ(t): (6.1)/(6.2) state-based, (42.1)/(42.2)
    /// output-based. `own` is this agent's last broadcast sample, `neighbours` its
    /// neighbours' last samples in the order of `spec.neighbours`. An event is
    /// `trigger_value(..) > 0`.
    pub fn trigger_value(&self, t: f64, own: &Sample, neighbours: &[&Sample]) -> f64 {
        debug_assert_eq!(neighbours.len(), self.spec.neighbours.len());
        match &self.state {
            AgentState::Leader(l) => l.trigger_value(&self.spec, t, own),
            AgentState::Follower(f) => f.trigger_value(&self.spec, t, own, neighbours),
        }
    }

    /// Whether instant `k` (time `t`) is an event under the agent's rule, with the
    /// samples broadcast before tₖ; the paper's rules fire when `trigger_value > 0`.
    pub fn fires(&self, k: u64, t: f64, own: &Sample, neighbours: &[&Sample]) -> bool {
        self.trigger
            .fires(k, || self.trigger_value(t, own, neighbours))
    }

    /// One forward-Euler step of length `dt` from time `t` of every state of the
    /// agent, with the samples in force right after this instant's events. Under the
    /// `static` rule the adaptive parameters are put back to their values before the
    /// step (their initial values), which is the same as not integrating their laws:
    /// within a step every derivative uses the values at tₖ.
    ///
    /// `Err` names the first quantity the step left non-finite (the input, a state,
    /// an adaptive parameter or the rule's internal variable): the run has diverged.
    pub fn advance(
        &mut self,
        t: f64,
        dt: f64,
        own: &Sample,
        neighbours: &[&Sample],
    ) -> Result<(), Quantity> {
        debug_assert_eq!(neighbours.len(), self.spec.neighbours.len());
        let f_after = self
            .trigger
            .needs_after_step()
            .then(|| self.trigger_value(t, own, neighbours));
        let frozen = (!self.trigger.adapts()).then(|| self.adaptive());
        let spec = &self.spec;
        let plant = &mut self.plant;
        let stepped = match &mut self.state {
            AgentState::Leader(l) => l.advance(spec, plant, dt, own),
            AgentState::Follower(f) => f.advance(spec, plant, dt, own, neighbours),
        };
        if let Some(a) = frozen {
            self.restore_adaptive(&a);
        }
        stepped?;
        if let Some(f) = f_after {
            self.trigger.after_step(dt, f);
        }
        match self.trigger.eta() {
            Some(eta) => finite::scalar(eta, Quantity::Eta),
            None => Ok(()),
        }
    }

    fn restore_adaptive(&mut self, a: &Adaptive) {
        match &mut self.state {
            AgentState::Leader(l) => {
                if let Some(g) = a.gamma {
                    l.gamma = g;
                }
            }
            AgentState::Follower(f) => {
                if let (Some(varphi), Some(phi), Some(d)) = (a.varphi, a.phi, a.d) {
                    f.varphi = varphi;
                    f.phi = phi;
                    f.d = d;
                }
            }
        }
    }

    /// The adaptive parameters, for reports and traces.
    pub fn adaptive(&self) -> Adaptive {
        match &self.state {
            AgentState::Leader(l) => Adaptive {
                gamma: Some(l.gamma),
                varphi: None,
                phi: None,
                d: None,
            },
            AgentState::Follower(f) => Adaptive {
                gamma: None,
                varphi: Some(f.varphi),
                phi: Some(f.phi),
                d: Some(f.d),
            },
        }
    }

    /// Heading, speed and guard count of a unicycle plant (None for the linear one).
    pub fn vehicle(&self) -> Option<crate::plant::Vehicle> {
        self.plant.vehicle()
    }

    /// The compensation estimate yᵢ of a follower (None for leaders).
    pub fn y(&self) -> Option<&DVector<f64>> {
        match &self.state {
            AgentState::Leader(_) => None,
            AgentState::Follower(f) => Some(&f.y),
        }
    }
}

/// The adaptive parameters of one agent: γ for leaders; φ, ϕ, d for followers.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Adaptive {
    pub gamma: Option<f64>,
    pub varphi: Option<f64>,
    pub phi: Option<f64>,
    pub d: Option<f64>,
}

/// ‖x − y‖² summed in index order.
pub(crate) fn dist2(x: &DVector<f64>, y: &DVector<f64>) -> f64 {
    let mut s = 0.0;
    for i in 0..x.len() {
        let e = x[i] - y[i];
        s += e * e;
    }
    s
}
