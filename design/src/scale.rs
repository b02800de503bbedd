//! The scale of the stress: how large Ω may be for the forward-Euler closed loop at the
//! scenario's dt, with the adaptive gains' growth, and the scale a swarm runs with.
//!
//! Why this exists: a designed stress comes normalized (‖w‖₂ = 1), and that
//! normalization, not the loop, then decides how fast the followers form: at n = 300
//! the slowest follower mode of a ‖w‖ = 1 stress takes hours. Scaling Ω by s changes
//! neither the formation (Ω·[P 1] = 0 for any s) nor Assumption 2, but it scales every
//! rate of the followers' compensation estimator — and its Euler step's stability.
//!
//! The derivation. With perfect sampling, the followers' estimator (3) is
//! yₖ₊₁ = yₖ − dt·Dₖθₖ, θ = s(Ω_ff y + Ω_fl v_l), so θₖ₊₁ = (I − dt·s·Ω_ff Dₖ)θₖ (9).
//! In the norm V = θᵀ(sΩ_ff)⁻¹θ,
//!   Vₖ₊₁ − Vₖ = −2dt·θᵀDθ + dt²·s·θᵀDΩ_ffDθ ≤ −dt·(2 − dt·s·λ_max(Ω_ff)·max dᵢ)·θᵀDθ,
//! so every step contracts while q = dt·s·λ_max(Ω_ff)·max dᵢ < 2 (and no mode
//! oscillates while q ≤ 1). The gains dᵢ only grow (ḋᵢ = ‖θ̂ᵢ‖², and φᵢ, ϕᵢ, γᵢ are
//! monotone too, but only dᵢ enters the step), so q must hold for the largest dᵢ the run
//! reaches. That growth comes from the transient after each target change: at t = 0
//! (y = 0) follower i starts at θᵢ = −s·Σ_{j∈V_l} wᵢⱼvⱼ and, near the leaders where θ is
//! large, decays at about s·dᵢ·Ωᵢᵢ, so
//!   Δdᵢ ≈ ∫‖θᵢ‖² dt ≈ s·G,   G = maxᵢ ‖Σ_{j∈V_l} wᵢⱼvⱼ‖² / (2·d₀·Ωᵢᵢ)
//! (unscaled w, Ω; a maneuver adds one such term per target switch, with the change of
//! the vⱼ; G is the largest over the file's scenarios and maneuvers). This estimate is
//! not a bound: it neglects the coupling between followers and the growth of dᵢ itself,
//! which both shorten the transient. Measured on the formations of the convergence
//! benchmark (10 to 1000 agents, `cargo bench -p common --bench convergence`), the
//! largest dᵢ the runs reach is 1.3–3.4× below d₀ + s·G. The proven bound,
//! Σᵢ Δdᵢ ≤ V₀/((2 − q)·d₀) from summing the contraction over the steps, holds for the
//! sum over all followers and is too loose to choose s from at large n.
//!
//! The rule: the admissible scales are those with dt·s·λ_max(Ω_ff)·(d₀ + s·G) ≤ 1, half
//! the stability limit 2 (a margin of 2 for the estimate and for the sampled θ̂ the
//! triggers leave); `stress_scale = "auto"` takes the largest of them, which is also the
//! fastest, since the slowest mode's rate s·d₀·λ_min(Ω_ff) grows with s. A given scale is
//! checked against the same range.

use nalgebra::DVector;

/// Half the stability limit q < 2 of the estimator's Euler step.
pub const MARGIN_Q: f64 = 1.0;
/// The stability limit of q = dt·s·λ_max(Ω_ff)·max dᵢ.
pub const LIMIT_Q: f64 = 2.0;

/// What the scale of a swarm's stress is and where it stands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaleAnalysis {
    /// The scale s the swarm runs with (Ω in force = s·Ω of the design).
    pub scale: f64,
    /// Whether `scale` was chosen here (`stress_scale = "auto"`).
    pub auto: bool,
    /// The largest admissible scale (q ≤ [`MARGIN_Q`] with the growth estimate).
    pub admissible: f64,
    /// The largest scale below the stability limit (q < [`LIMIT_Q`]) with the estimate.
    pub limit: f64,
    /// G: the estimated growth of max dᵢ per unit of scale.
    pub growth: f64,
    /// The estimated largest dᵢ at `scale`: d₀ + scale·G.
    pub d_max: f64,
    /// q = dt·scale·λ_max(Ω_ff)·d_max at `scale`.
    pub q: f64,
}

impl ScaleAnalysis {
    /// Whether the scale in force is within the admissible range (q ≤ 1).
    pub fn admissible(&self) -> bool {
        self.q <= MARGIN_Q * (1.0 + 1e-9)
    }

    /// Whether the scale in force is predicted to make the Euler step diverge.
    pub fn beyond_limit(&self) -> bool {
        self.q >= LIMIT_Q
    }
}

/// The growth estimate of one target change for follower `i`: ‖Σⱼ wᵢⱼΔvⱼ‖²/(2d₀Ωᵢᵢ)
/// over its leader neighbours (`leader_terms`: (wᵢⱼ, Δvⱼ)), Ωᵢᵢ = `diag`.
pub fn follower_growth(leader_terms: &[(f64, &DVector<f64>)], diag: f64, d0: f64) -> f64 {
    let Some(first) = leader_terms.first() else {
        return 0.0;
    };
    let mut theta = DVector::zeros(first.1.len());
    for &(w, dv) in leader_terms {
        theta.axpy(w, dv, 1.0);
    }
    if diag > 0.0 {
        theta.norm_squared() / (2.0 * d0 * diag)
    } else {
        0.0
    }
}

/// The largest s ≥ 0 with dt·s·λ_max·(d₀ + s·G) ≤ `q`.
pub fn largest_scale(q: f64, dt: f64, lambda_max: f64, d0: f64, growth: f64) -> f64 {
    let b = dt * lambda_max * d0;
    let a = dt * lambda_max * growth;
    let positive = |x: f64| x > 0.0;
    if !positive(lambda_max) || !positive(b) {
        return f64::INFINITY;
    }
    if !positive(a) {
        return q / b;
    }
    // a s² + b s − q = 0, the positive root, written to avoid cancellation.
    2.0 * q / (b + (b * b + 4.0 * a * q).sqrt())
}

/// The scale analysis for a stress whose Ω_ff has largest eigenvalue `lambda_max`
/// (unscaled), growth estimate `growth` (G, unscaled), at step `dt` with d₀ = `d0`:
/// `given` is the file's scale, `None` for `"auto"`.
pub fn analyse(
    given: Option<f64>,
    dt: f64,
    lambda_max: f64,
    d0: f64,
    growth: f64,
) -> ScaleAnalysis {
    let admissible = largest_scale(MARGIN_Q, dt, lambda_max, d0, growth);
    let limit = largest_scale(LIMIT_Q, dt, lambda_max, d0, growth);
    let scale = match given {
        Some(s) => s,
        None if admissible.is_finite() => admissible,
        None => 1.0,
    };
    let d_max = d0 + scale * growth;
    ScaleAnalysis {
        scale,
        auto: given.is_none(),
        admissible,
        limit,
        growth,
        d_max,
        q: dt * scale * lambda_max * d_max,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_largest_scale_meets_the_rule_exactly() {
        let (dt, lmax, d0, g) = (0.01, 0.3, 6.0, 1.1);
        for q in [MARGIN_Q, LIMIT_Q] {
            let s = largest_scale(q, dt, lmax, d0, g);
            let got = dt * s * lmax * (d0 + s * g);
            assert!((got - q).abs() < 1e-12, "q = {q}: {got}");
        }
        // Without growth it is q/(dt·λ·d₀).
        assert!((largest_scale(1.0, dt, lmax, d0, 0.0) - 1.0 / (dt * lmax * d0)).abs() < 1e-12);
        // Larger growth, smaller scale.
        assert!(largest_scale(1.0, dt, lmax, d0, 10.0) < largest_scale(1.0, dt, lmax, d0, 1.0));
    }

    #[test]
    fn auto_takes_the_admissible_scale_and_a_given_one_is_checked() {
        let auto = analyse(None, 0.01, 0.3, 6.0, 1.1);
        assert!(auto.auto && auto.admissible() && !auto.beyond_limit());
        assert!((auto.q - MARGIN_Q).abs() < 1e-9);
        assert_eq!(auto.scale, auto.admissible);
        let given = analyse(Some(1.0), 0.01, 0.3, 6.0, 1.1);
        assert!(!given.auto && given.admissible() && given.q < auto.q);
        let oversized = analyse(Some(3.0 * auto.limit), 0.01, 0.3, 6.0, 1.1);
        assert!(!oversized.admissible() && oversized.beyond_limit());
        assert!(auto.limit > auto.admissible);
    }

    #[test]
    fn growth_of_one_follower() {
        let v1 = DVector::from_vec(vec![3.0, 0.0]);
        let v2 = DVector::from_vec(vec![0.0, 4.0]);
        // θ = 0.5·(3, 0) + 0.5·(0, 4) = (1.5, 2): ‖θ‖² = 6.25; / (2·6·0.25) = 2.0833…
        let g = follower_growth(&[(0.5, &v1), (0.5, &v2)], 0.25, 6.0);
        assert!((g - 6.25 / 3.0).abs() < 1e-12);
        assert_eq!(follower_growth(&[], 1.0, 6.0), 0.0);
    }
}
