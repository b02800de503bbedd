//! `static`: the paper's functions (6.x)/(42.x) with every adaptive parameter frozen
//! at its initial value: γᵢ = γᵢ(0) for leaders, φᵢ = φᵢ(0), ϕᵢ = ϕᵢ(0) and the
//! coupling dᵢ = dᵢ(0) of (3) for followers. It is the static event-triggered
//! design the adaptive one is meant to improve on; the laws (7.x)/(43.x) and ḋᵢ are
//! simply not integrated (see `Trigger::adapts`).

use super::rule::{Param, Params, Rule, RuleError};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Static;

impl Rule for Static {
    const NAME: &'static str = "static";
    const HELP: &'static str = "fᵢ(tₖ) > 0 with the adaptive parameters frozen at their initial values";
    const PARAMS: &'static [Param] = &[];

    fn from_params(_: &Params) -> Result<Self, RuleError> {
        Ok(Static)
    }

    fn params(&self) -> Vec<(String, f64)> {
        Vec::new()
    }

    /// tₖ is an event when fᵢ(tₖ) > 0, as in (5).
    fn fires(&self, _eta: f64, _k: u64, f: impl FnOnce() -> f64) -> bool {
        f() > 0.0
    }

    fn adapts(&self) -> bool {
        false
    }
}
