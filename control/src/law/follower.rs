//! A follower: protocol (3) / (40) with trigger (6.2) / (42.2) and laws (7.2)–(7.3) /
//! (43.2)–(43.3).

use nalgebra::DVector;

use wire::{AdaptiveInit, Scheme};

use super::finite::{scalar, vector, Quantity};
use super::spec::{dist2, AgentSpec, Sample};
use crate::linalg::{euler, matvec, norm2, observer_derivative};
use crate::plant::Plant;

#[derive(Debug, Clone)]
pub struct FollowerState {
    /// True state pᵢ.
    pub p: DVector<f64>,
    /// Observer state zᵢ (output-based scheme).
    pub z: DVector<f64>,
    /// yᵢ, the estimate of the compensation (3).
    pub y: DVector<f64>,
    /// dᵢ, the adaptive coupling of (3).
    pub d: f64,
    /// φᵢ, weight of ‖ε_p‖² in (6.2), law (7.2).
    pub varphi: f64,
    /// ϕᵢ, weight of dᵢ‖ε_y‖² in (6.2), law (7.3).
    pub phi: f64,
}

/// θ̂ᵢ = Σⱼ wᵢⱼ(ŷᵢ − ĉⱼ), ĉⱼ = ŷⱼ for followers and vⱼ for leaders (3), and
/// ξ̂ᵢ = Σⱼ wᵢⱼ(p̂ᵢ − p̂ⱼ) (6.2) (η̂ᵢ with ẑ in (42.2)); neighbours in ascending id.
fn combined(
    spec: &AgentSpec,
    own: &Sample,
    neighbours: &[&Sample],
) -> (DVector<f64>, DVector<f64>) {
    let mut theta = DVector::zeros(own.comp.len());
    let mut xi = DVector::zeros(own.state.len());
    for (nb, s) in spec.neighbours.iter().zip(neighbours) {
        let w = nb.weight;
        for c in 0..theta.len() {
            theta[c] += w * (own.comp[c] - s.comp[c]);
        }
        for c in 0..xi.len() {
            xi[c] += w * (own.state[c] - s.state[c]);
        }
    }
    (theta, xi)
}

impl FollowerState {
    pub fn new(p: DVector<f64>, z: DVector<f64>, y: DVector<f64>, init: &AdaptiveInit) -> Self {
        FollowerState {
            p,
            z,
            y,
            d: init.d0,
            varphi: init.varphi0,
            phi: init.phi0,
        }
    }

    fn measured<'a>(&'a self, spec: &AgentSpec) -> &'a DVector<f64> {
        match spec.scheme {
            Scheme::State => &self.p,
            Scheme::Output => &self.z,
        }
    }

    /// (6.2): φᵢ‖ε_p‖² + ϕᵢdᵢ‖ε_y‖² − ‖ξ̂ᵢ‖² − ‖θ̂ᵢ‖² − μ₂e^(−ϖ₂t); (42.2) likewise with ẑ.
    pub(crate) fn trigger_value(
        &self,
        spec: &AgentSpec,
        t: f64,
        own: &Sample,
        neighbours: &[&Sample],
    ) -> f64 {
        let (theta, xi) = combined(spec, own, neighbours);
        let eps_p2 = dist2(&own.state, self.measured(spec));
        let eps_y2 = dist2(&own.comp, &self.y);
        self.varphi * eps_p2 + self.phi * self.d * eps_y2
            - norm2(&xi)
            - norm2(&theta)
            - spec.trigger.mu * (-spec.trigger.varpi * t).exp()
    }

    pub(crate) fn advance(
        &mut self,
        spec: &AgentSpec,
        plant: &mut Plant,
        dt: f64,
        own: &Sample,
        neighbours: &[&Sample],
    ) -> Result<(), Quantity> {
        let (theta, _) = combined(spec, own, neighbours);
        // uᵢ = K p̂ᵢ + ŷᵢ (3), or K ẑᵢ + ŷᵢ (40).
        let mut u = matvec(&spec.k_gain, &own.state);
        for i in 0..u.len() {
            u[i] += own.comp[i];
        }
        vector(&u, Quantity::Input)?;
        // ẏᵢ = −dᵢθ̂ᵢ, ḋᵢ = θ̂ᵢᵀθ̂ᵢ (3).
        let mut dy = theta.clone();
        for v in dy.iter_mut() {
            *v *= -self.d;
        }
        let dd = norm2(&theta);
        // φ̇ᵢ = ‖ε_p‖² (7.2), ϕ̇ᵢ = dᵢ‖ε_y‖² (7.3).
        let dvarphi = dist2(&own.state, self.measured(spec));
        let dphi = self.d * dist2(&own.comp, &self.y);
        // ż (40) with pᵢ(tₖ), then the plant's step of pᵢ (`crate::plant`).
        let dz = observer_derivative(spec, &self.p, &self.z, &u, plant.measured_output());
        plant.step(dt, &u, &mut self.p);
        if let Some(dz) = dz {
            euler(&mut self.z, dt, &dz);
        }
        euler(&mut self.y, dt, &dy);
        self.d += dt * dd;
        self.varphi += dt * dvarphi;
        self.phi += dt * dphi;
        vector(&self.p, Quantity::State)?;
        vector(&self.z, Quantity::Observer)?;
        vector(&self.y, Quantity::Estimate)?;
        scalar(self.d, Quantity::CouplingGain)?;
        scalar(self.varphi, Quantity::Varphi)?;
        scalar(self.phi, Quantity::Phi)
    }
}
