//! `continuous`: a broadcast at every instant (k = 1, 2, …; k = 0 is the initial
//! broadcast), so every neighbour always holds the current sample: the upper bound
//! on messages and the best error a sampled implementation of the protocol reaches.

use super::rule::{Param, Params, Rule, RuleError};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Continuous;

impl Rule for Continuous {
    const NAME: &'static str = "continuous";
    const HELP: &'static str = "a broadcast at every instant k ≥ 1";
    const PARAMS: &'static [Param] = &[];

    fn from_params(_: &Params) -> Result<Self, RuleError> {
        Ok(Continuous)
    }

    fn params(&self) -> Vec<(String, f64)> {
        Vec::new()
    }

    fn fires(&self, _eta: f64, k: u64, _f: impl FnOnce() -> f64) -> bool {
        k > 0
    }
}
