//! `dynamic`: a dynamic event-trigger in the sense of Girard (2015, "Dynamic
//! triggering mechanisms for event-triggered control", IEEE TAC 60(7)) built on the
//! paper's function. Its "static condition" is the paper's: the slack
//! sᵢ(t) = −fᵢ(t) of (6.1)/(6.2) or (42.1)/(42.2), threshold term μe^(−ϖt) included,
//! the adaptive laws running. Each agent keeps an internal variable ηᵢ ≥ 0 with
//!
//!   η̇ᵢ = −β ηᵢ + sᵢ,  ηᵢ(0) = η₀,
//!
//! and triggers when ηᵢ + θ·sᵢ < 0. In discrete time, at instant tₖ:
//!
//! - trigger iff  ηᵢ,ₖ + θ·sᵢ,ₖ⁻ < 0, with sᵢ,ₖ⁻ = −fᵢ(tₖ) on the samples broadcast
//!   before tₖ (what every rule sees at step (a));
//! - after the step, ηᵢ,ₖ₊₁ = max(0, ηᵢ,ₖ + dt·(−β ηᵢ,ₖ + sᵢ,ₖ⁺)), with sᵢ,ₖ⁺ = −fᵢ(tₖ)
//!   on the samples in force after tₖ's events and the adaptive parameters at tₖ (as
//!   every law of the Euler step; after an event εᵢ = 0). A non-finite slack (a
//!   leader without a target) leaves ηᵢ unchanged.
//!
//! In continuous time ηᵢ stays ≥ 0 by itself (between events sᵢ ≥ −ηᵢ/θ, so
//! η̇ᵢ ≥ −(β + 1/θ)ηᵢ); the max(0, ·) keeps it so under Euler steps with
//! dt·(β + 1/θ) > 1. Since ηᵢ ≥ 0, an event needs sᵢ < 0, that is fᵢ > 0: every
//! event of this rule satisfies the paper's condition, so the inter-event bound of
//! Theorems 2 and 4 (which rests on the threshold μe^(−ϖt) > 0) still excludes Zeno
//! behaviour. With η₀ = 0 and θ → ∞ the rule becomes `adaptive`.

use super::rule::{value, Param, Params, Rule, RuleError};

const BETA: Param = Param {
    name: "beta",
    default: Some(1.0),
    help: "dynamic: decay β > 0 of ηᵢ",
};
const THETA: Param = Param {
    name: "theta",
    default: Some(1.0),
    help: "dynamic: weight θ > 0 of the slack",
};
const ETA0: Param = Param {
    name: "eta0",
    default: Some(0.0),
    help: "dynamic: ηᵢ(0) ≥ 0",
};

/// β > 0 (decay of ηᵢ), θ > 0 (weight of the slack in the condition), η₀ ≥ 0; the
/// defaults β = 1, θ = 1, η₀ = 0 were fixed before any run, not tuned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamic {
    pub beta: f64,
    pub theta: f64,
    pub eta0: f64,
}

impl Rule for Dynamic {
    const NAME: &'static str = "dynamic";
    const HELP: &'static str = "ηᵢ + θ·sᵢ < 0 with η̇ᵢ = −βηᵢ + sᵢ on the slack sᵢ = −fᵢ (Girard 2015)";
    const PARAMS: &'static [Param] = &[BETA, THETA, ETA0];

    fn from_params(p: &Params) -> Result<Self, RuleError> {
        let rule = Dynamic {
            beta: value(p, &BETA),
            theta: value(p, &THETA),
            eta0: value(p, &ETA0),
        };
        for (param, x) in [(&BETA, rule.beta), (&THETA, rule.theta)] {
            if !(x.is_finite() && x > 0.0) {
                return Err(RuleError::of(param.name, format!("must be > 0, found {x}")));
            }
        }
        if !(rule.eta0.is_finite() && rule.eta0 >= 0.0) {
            return Err(RuleError::of(
                ETA0.name,
                format!("must be ≥ 0, found {}", rule.eta0),
            ));
        }
        Ok(rule)
    }

    fn params(&self) -> Vec<(String, f64)> {
        vec![
            (BETA.name.to_owned(), self.beta),
            (THETA.name.to_owned(), self.theta),
            (ETA0.name.to_owned(), self.eta0),
        ]
    }

    /// ηᵢ + θ·sᵢ < 0 with sᵢ = −fᵢ.
    fn fires(&self, eta: f64, _k: u64, f: impl FnOnce() -> f64) -> bool {
        eta + self.theta * (-f()) < 0.0
    }

    fn eta0(&self) -> Option<f64> {
        Some(self.eta0)
    }

    /// ηᵢ,ₖ₊₁ = max(0, ηᵢ,ₖ + dt·(−β ηᵢ,ₖ + sᵢ,ₖ⁺)), sᵢ,ₖ⁺ = −fᵢ after tₖ's events.
    fn next_eta(&self, eta: f64, dt: f64, f_after: f64) -> f64 {
        let slack = -f_after;
        if !slack.is_finite() {
            return eta;
        }
        (eta + dt * (-self.beta * eta + slack)).max(0.0)
    }
}
