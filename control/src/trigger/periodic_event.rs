//! `periodic-event`: periodic event-triggered control (Heemels, Donkers and Teel,
//! 2013): the paper's condition fᵢ(tₖ) > 0 of (5) with (6.x)/(42.x), evaluated only
//! on the sampling grid k = P, 2P, … Between grid instants nothing is sent, so the
//! inter-event time is at least P·dt by construction.

use super::periodic::{on_grid, PERIOD};
use super::rule::{instants, value, Param, Params, Rule, RuleError};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicEvent {
    pub period: u32,
}

impl Rule for PeriodicEvent {
    const NAME: &'static str = "periodic-event";
    const HELP: &'static str = "k = P, 2P, … and fᵢ(tₖ) > 0 (Heemels et al. 2013)";
    const PARAMS: &'static [Param] = &[PERIOD];

    fn from_params(p: &Params) -> Result<Self, RuleError> {
        Ok(PeriodicEvent {
            period: instants(&PERIOD, value(p, &PERIOD))?,
        })
    }

    fn params(&self) -> Vec<(String, f64)> {
        vec![(PERIOD.name.to_owned(), f64::from(self.period))]
    }

    fn fires(&self, _eta: f64, k: u64, f: impl FnOnce() -> f64) -> bool {
        on_grid(self.period, k) && f() > 0.0
    }
}
