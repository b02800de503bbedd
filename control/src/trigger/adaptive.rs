//! `adaptive`: the paper's rule (5) with (6.1)/(6.2) (state-based) or (42.1)/(42.2)
//! (output-based), the adaptive laws (7.x)/(43.x) running: the default, and
//! bit-identical to the project before rules were selectable.

use super::rule::{Params, Rule, RuleError};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adaptive;

impl Rule for Adaptive {
    const NAME: &'static str = "adaptive";
    const HELP: &'static str = "fᵢ(tₖ) > 0, the paper's rule (5); the adaptive laws run";
    const PARAMS: &'static [super::rule::Param] = &[];

    fn from_params(_: &Params) -> Result<Self, RuleError> {
        Ok(Adaptive)
    }

    fn params(&self) -> Vec<(String, f64)> {
        Vec::new()
    }

    /// tₖ is an event when fᵢ(tₖ) > 0 (eq. (5)).
    fn fires(&self, _eta: f64, _k: u64, f: impl FnOnce() -> f64) -> bool {
        f() > 0.0
    }
}
