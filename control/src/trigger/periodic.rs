//! `periodic`: time-triggered sampling, a broadcast every `period` instants (at
//! k = P, 2P, 3P, … after the initial broadcast at t₀): the communication a
//! sampled-data design with sampling time P·dt spends. The adaptive laws still run
//! (they drive dᵢ of (3)); the triggering function is never evaluated.

use super::rule::{instants, value, Param, Params, Rule, RuleError};

/// `period`: instants between samplings, shared with `periodic-event`. The default,
/// 10 (0.1 s at dt = 0.01 s), was fixed before any run, not tuned.
pub(super) const PERIOD: Param = Param {
    name: "period",
    default: Some(10.0),
    help: "periodic, periodic-event: instants between samplings (≥ 1)",
};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Periodic {
    pub period: u32,
}

/// Whether instant k is on the sampling grid k = P, 2P, … (k = 0 is the initial
/// broadcast, not an event).
pub(super) fn on_grid(period: u32, k: u64) -> bool {
    k > 0 && k.is_multiple_of(u64::from(period.max(1)))
}

impl Rule for Periodic {
    const NAME: &'static str = "periodic";
    const HELP: &'static str = "k = P, 2P, …: time-triggered, every `period` instants";
    const PARAMS: &'static [Param] = &[PERIOD];

    fn from_params(p: &Params) -> Result<Self, RuleError> {
        Ok(Periodic {
            period: instants(&PERIOD, value(p, &PERIOD))?,
        })
    }

    fn params(&self) -> Vec<(String, f64)> {
        vec![(PERIOD.name.to_owned(), f64::from(self.period))]
    }

    fn fires(&self, _eta: f64, k: u64, _f: impl FnOnce() -> f64) -> bool {
        on_grid(self.period, k)
    }
}
