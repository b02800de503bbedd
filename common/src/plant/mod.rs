//! The true plant of an agent: what its state pᵢ does under its input uᵢ.
//!
//! Why this exists: the paper designs for the linear system ṗ = Ap + Bu (1), and its
//! Case 2 vehicles are unicycles (56) that it replaces by double integrators through
//! dynamic feedback linearization. The control law, the observer (40), the triggers
//! and the samples on the wire only ever see pᵢ, ẑᵢ and uᵢ; which plant turns uᵢ
//! into the next pᵢ is this module's business alone, one file per variant:
//!
//! - [`linear`]: ṗ = Ap + Bu (1), one forward-Euler step — the project's model so far;
//! - [`unicycle`]: the unicycle (56) with its speed as an extra state, driven through
//!   the inverse of its decoupling matrix so that p = (x, v̄ cos θ, y, v̄ sin θ) is a
//!   double integrator away from v̄ = 0, with an explicit guard at v̄ = 0.
//!
//! [`PlantModel`] is the plain, serializable choice (scenario file, slice, wire);
//! [`Plant`] is the running plant inside one agent.

pub mod linear;
pub mod unicycle;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

pub use linear::Linear;
pub use unicycle::{Unicycle, UnicycleParams};

/// Which plant an agent's true state follows (`[plant]` of the scenario file).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PlantModel {
    /// ṗ = Ap + Bu (1), the paper's model.
    #[default]
    Linear,
    /// The unicycle (56) feedback-linearized to Case 2's double integrators.
    Unicycle(UnicycleParams),
}

impl PlantModel {
    /// `linear` / `unicycle`, as in the scenario file.
    pub fn name(&self) -> &'static str {
        match self {
            PlantModel::Linear => "linear",
            PlantModel::Unicycle(_) => "unicycle",
        }
    }

    /// Whether this plant can run with the linear model (A, B) the controller was
    /// designed for; the message says why not.
    pub fn check(&self, a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<(), String> {
        match self {
            PlantModel::Linear => Ok(()),
            PlantModel::Unicycle(params) => {
                params.check()?;
                unicycle::check_linearized(a, b)
            }
        }
    }
}

/// The vehicle behind a nonlinear plant, as reports and traces show it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Vehicle {
    /// Heading θ, rad, in [−π, π).
    pub heading: f64,
    /// Signed forward speed v̄.
    pub speed: f64,
    /// Euler steps in which the singularity guard was active (|v̄| below the
    /// minimum speed in the inverse of the decoupling matrix).
    pub guard_steps: u64,
    /// Times the guard switched on (passages through low speed, and the final rest).
    pub guard_entries: u64,
    /// The step the guard episode in force began, if the guard is active now.
    pub guard_since: Option<u64>,
    /// Largest turn rate |ω| commanded so far, rad/s (at most ‖u‖/v_min).
    pub max_turn_rate: f64,
}

/// The running plant of one agent.
#[derive(Debug, Clone)]
pub enum Plant {
    Linear(Linear),
    Unicycle(Unicycle),
}

impl Plant {
    /// The plant of `model` at the initial state `p0`, and the initial pᵢ it gives
    /// (p0 itself for the linear plant; for the unicycle the p of the heading and
    /// speed derived from p0, equal to p0 up to rounding).
    pub fn new(
        model: &PlantModel,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        p0: DVector<f64>,
    ) -> (Plant, DVector<f64>) {
        match model {
            PlantModel::Linear => (Plant::Linear(Linear::new(a, b)), p0),
            PlantModel::Unicycle(params) => {
                let u = Unicycle::from_p(p0.as_slice(), *params);
                let p = DVector::from_column_slice(&u.p());
                (Plant::Unicycle(u), p)
            }
        }
    }

    /// One step of length `dt` under the input `u`, held over the step; `p` is the
    /// state pᵢ at tₖ on entry and pᵢ(tₖ₊₁) on return.
    pub fn step(&mut self, dt: f64, u: &DVector<f64>, p: &mut DVector<f64>) {
        match self {
            Plant::Linear(l) => l.step(dt, u, p),
            Plant::Unicycle(v) => {
                v.step(dt, [u[0], u[1]]);
                p.copy_from_slice(&v.p());
            }
        }
    }

    /// Puts the plant at state `p` (a restarted agent resuming from its last sample):
    /// a unicycle takes the heading and speed of p's velocity, and `p` becomes the p
    /// of that vehicle (equal up to rounding); the linear plant has no state of its own.
    pub fn reset_to(&mut self, p: &mut DVector<f64>) {
        if let Plant::Unicycle(v) = self {
            let mut fresh = Unicycle::from_p(p.as_slice(), v.params);
            fresh.steps = v.steps;
            *v = fresh;
            p.copy_from_slice(&v.p());
        }
    }

    /// Heading, speed and guard count of a unicycle; None for the linear plant.
    pub fn vehicle(&self) -> Option<Vehicle> {
        match self {
            Plant::Linear(_) => None,
            Plant::Unicycle(v) => Some(v.vehicle()),
        }
    }
}
