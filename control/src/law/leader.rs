//! A leader: protocol (2) / (40) with trigger (6.1) / (42.1) and law (7.1) / (43.1).

use nalgebra::DVector;

use wire::Scheme;

use super::finite::{scalar, vector, Quantity};
use super::spec::{dist2, AgentSpec, Sample};
use crate::linalg::{euler, matvec, observer_derivative};
use crate::plant::Plant;

#[derive(Debug, Clone)]
pub struct LeaderState {
    /// True state pᵢ.
    pub p: DVector<f64>,
    /// Observer state zᵢ (output-based scheme).
    pub z: DVector<f64>,
    /// γᵢ, eq. (7.1).
    pub gamma: f64,
    /// p*ᵢ, supplied by the coordinator.
    pub target: Option<DVector<f64>>,
    /// vᵢ with (A+BK)p*ᵢ + Bvᵢ = 0 (Remark 3).
    pub v: DVector<f64>,
}

impl LeaderState {
    pub fn new(p: DVector<f64>, z: DVector<f64>, gamma0: f64, m: usize) -> Self {
        LeaderState {
            p,
            z,
            gamma: gamma0,
            target: None,
            v: DVector::zeros(m),
        }
    }

    fn measured<'a>(&'a self, spec: &AgentSpec) -> &'a DVector<f64> {
        match spec.scheme {
            Scheme::State => &self.p,
            Scheme::Output => &self.z,
        }
    }

    /// (6.1): γᵢ‖ε‖² − ‖p̂ᵢ − p*ᵢ‖² − μ₁e^(−ϖ₁t); (42.1) with ẑᵢ, zᵢ in place of p̂ᵢ, pᵢ.
    pub(crate) fn trigger_value(&self, spec: &AgentSpec, t: f64, own: &Sample) -> f64 {
        let Some(target) = &self.target else {
            return f64::NEG_INFINITY;
        };
        let eps2 = dist2(&own.state, self.measured(spec));
        let off_target = dist2(&own.state, target);
        self.gamma * eps2 - off_target - spec.trigger.mu * (-spec.trigger.varpi * t).exp()
    }

    pub(crate) fn advance(
        &mut self,
        spec: &AgentSpec,
        plant: &mut Plant,
        dt: f64,
        own: &Sample,
    ) -> Result<(), Quantity> {
        // uᵢ = K p̂ᵢ + vᵢ (2), or K ẑᵢ + vᵢ (40).
        let mut u = matvec(&spec.k_gain, &own.state);
        for i in 0..u.len() {
            u[i] += self.v[i];
        }
        vector(&u, Quantity::Input)?;
        // γ̇ᵢ = ‖ε‖² (7.1)/(43.1), with the values at tₖ.
        let dgamma = dist2(&own.state, self.measured(spec));
        // ż (40) with pᵢ(tₖ), then the plant's step of pᵢ (`crate::plant`).
        let dz = observer_derivative(spec, &self.p, &self.z, &u, plant.measured_output());
        plant.step(dt, &u, &mut self.p);
        if let Some(dz) = dz {
            euler(&mut self.z, dt, &dz);
        }
        self.gamma += dt * dgamma;
        vector(&self.p, Quantity::State)?;
        vector(&self.z, Quantity::Observer)?;
        scalar(self.gamma, Quantity::Gamma)
    }
}
