//! One agent of the swarm: its states, its plant and its triggering rule, advanced
//! one instant at a time by the control law of its role.
//!
//! No clock, no async, no network: the caller passes the time, the agent's own last
//! broadcast sample and its neighbours' last samples (in ascending neighbour id). The
//! in-process reference and the agent process call exactly these functions, so both
//! give the same bits.

use nalgebra::DVector;
use wire::{Adaptive, AgentSlice, Extras, Role, Scheme};

use super::finite::{self, Quantity};
use super::follower::FollowerState;
use super::leader::LeaderState;
use super::spec::{AgentSpec, Sample};
use crate::plant::{Plant, PlantModel};
use crate::slice::{matrix, neighbours, BuildError};
use crate::trigger::{Trigger, TriggerRule};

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
    /// The agent of `slice`, at its initial state: its rule and plant built by the
    /// registries from the slice's specs (an unknown name or a bad parameter is an
    /// error naming it). The slice must have passed [`wire::AgentSlice::check`]. A
    /// leader starts without a target: call [`Agent::set_target`] before the first
    /// instant.
    pub fn new(slice: &AgentSlice) -> Result<Agent, BuildError> {
        let spec = AgentSpec {
            index: slice.index(),
            role: slice.role,
            scheme: slice.scheme,
            neighbours: neighbours(slice),
            trigger: slice.trigger(),
            a: matrix(&slice.a),
            b: matrix(&slice.b),
            k_gain: matrix(&slice.k_gain),
            c: slice.c.as_ref().map(matrix),
            f_gain: slice.f_gain.as_ref().map(matrix),
        };
        let rule = TriggerRule::from_spec(&slice.rule).map_err(BuildError::Rule)?;
        let model =
            PlantModel::from_spec(&slice.plant, &spec.a, &spec.b).map_err(BuildError::Plant)?;
        let m = slice.inputs();
        let p0 = DVector::from_column_slice(&slice.p0);
        let z0 = DVector::from_column_slice(&slice.z0);
        let (plant, p0) = Plant::new(&model, &spec.a, &spec.b, p0);
        let state = match spec.role {
            Role::Leader => AgentState::Leader(LeaderState::new(p0, z0, slice.gamma0, m)),
            Role::Follower => AgentState::Follower(FollowerState::new(
                p0,
                z0,
                DVector::zeros(m),
                &slice.adaptive(),
            )),
        };
        Ok(Agent {
            spec,
            state,
            plant,
            trigger: Trigger::new(rule),
        })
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

    /// How many components an external plant's measurement has: d (pᵢ, state-based)
    /// or r (qᵢ = Cpᵢ, output-based); `None` for a plant simulated here.
    pub fn measurement_len(&self) -> Option<usize> {
        self.plant.external()?;
        Some(match &self.spec.c {
            Some(c) if self.spec.scheme == Scheme::Output => c.nrows(),
            _ => self.spec.a.nrows(),
        })
    }

    /// Takes an external plant's measurement: pᵢ itself (state-based), or qᵢ = Cpᵢ
    /// for the observer (output-based; pᵢ, which the agent cannot know, is then its
    /// estimate zᵢ). `Err` (nothing applied) for a plant simulated here or a
    /// measurement of the wrong length.
    pub fn measure(&mut self, values: &[f64]) -> Result<(), String> {
        let Some(len) = self.measurement_len() else {
            return Err("the plant is simulated in this process".into());
        };
        if values.len() != len {
            return Err(format!(
                "a measurement of {} components, expected {len}",
                values.len()
            ));
        }
        let output = self.spec.scheme == Scheme::Output;
        let (p, z) = match &mut self.state {
            AgentState::Leader(l) => (&mut l.p, &l.z),
            AgentState::Follower(f) => (&mut f.p, &f.z),
        };
        if output {
            p.copy_from(z);
        } else {
            p.copy_from_slice(values);
        }
        if let Some(s) = self.plant.external_mut() {
            s.note(values);
            if output {
                s.output = Some(DVector::from_column_slice(values));
            }
        }
        Ok(())
    }

    /// The input uᵢ of the last step, for an external plant.
    pub fn plant_input(&self) -> Option<&DVector<f64>> {
        self.plant.external()?.input.as_ref()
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

    /// What the plant reports of itself after `steps` instants of `dt` (its
    /// registry entry's named figures; empty for the linear plant).
    pub fn plant_extras(&self, steps: u64, dt: f64) -> Extras {
        self.plant.report(steps, dt)
    }

    /// The compensation estimate yᵢ of a follower (None for leaders).
    pub fn y(&self) -> Option<&DVector<f64>> {
        match &self.state {
            AgentState::Leader(_) => None,
            AgentState::Follower(f) => Some(&f.y),
        }
    }
}
