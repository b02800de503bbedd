//! Divergence as an error: the quantity of an agent that stopped being a finite number.
//!
//! Why this exists: forward Euler with the growing adaptive gains dᵢ can lose
//! stability (an oversized stress, a step too long), and then states, inputs and
//! gains overflow to ±∞ and NaN within a few hundred instants. Carried on silently,
//! such a run ends with NaN errors (JSON `null`) and counts that mean nothing. Every
//! Euler step therefore checks what it produced, and the first quantity that is not
//! finite stops the run in every mode with an error naming the agent, the instant and
//! the quantity ([`Diverged`]).

use nalgebra::DVector;

/// Which quantity of an agent stopped being finite.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// The input uᵢ of (2)/(3)/(40).
    Input,
    /// The true state pᵢ.
    State,
    /// The observer state zᵢ (40).
    Observer,
    /// A follower's compensation estimate yᵢ (3).
    Estimate,
    /// A follower's adaptive coupling dᵢ (3).
    CouplingGain,
    /// φᵢ of (7.2)/(43.2).
    Varphi,
    /// ϕᵢ of (7.3)/(43.3).
    Phi,
    /// A leader's γᵢ of (7.1)/(43.1).
    Gamma,
    /// The dynamic rule's internal variable ηᵢ.
    Eta,
}

impl Quantity {
    /// What the quantity is, for error messages.
    pub fn describe(self) -> &'static str {
        match self {
            Quantity::Input => "its input u",
            Quantity::State => "its state p",
            Quantity::Observer => "its observer state z",
            Quantity::Estimate => "its compensation estimate y",
            Quantity::CouplingGain => "its adaptive coupling gain d",
            Quantity::Varphi => "its adaptive parameter φ (varphi)",
            Quantity::Phi => "its adaptive parameter ϕ (phi)",
            Quantity::Gamma => "its adaptive parameter γ (gamma)",
            Quantity::Eta => "its dynamic-trigger variable η",
        }
    }
}

/// Agent `agent` (1-based) produced a non-finite `quantity` in the Euler step of
/// instant `instant`.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "agent {agent} diverged at instant {instant} (t = {time_s} s): {} is not finite \
     (the forward-Euler step lost stability; `coordinator design` shows the admissible \
     stress scale at this dt)",
    quantity.describe()
)]
pub struct Diverged {
    pub agent: usize,
    pub instant: u64,
    pub time_s: f64,
    pub quantity: Quantity,
}

/// `Err(q)` unless every entry of `x` is finite.
pub(crate) fn vector(x: &DVector<f64>, q: Quantity) -> Result<(), Quantity> {
    if x.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(q)
    }
}

/// `Err(q)` unless `x` is finite.
pub(crate) fn scalar(x: f64, q: Quantity) -> Result<(), Quantity> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(q)
    }
}
