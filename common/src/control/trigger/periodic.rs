//! `periodic`: time-triggered sampling, a broadcast every `period` instants (at
//! k = P, 2P, 3P, … after the initial broadcast at t₀): the communication a
//! sampled-data design with sampling time P·dt spends. The adaptive laws still run
//! (they drive dᵢ of (3)); the triggering function is never evaluated.

use super::RuleError;

/// Whether instant k is on the sampling grid k = P, 2P, … (k = 0 is the initial
/// broadcast, not an event).
pub(super) fn on_grid(period: u32, k: u64) -> bool {
    k > 0 && k.is_multiple_of(u64::from(period.max(1)))
}

pub(super) fn fires(period: u32, k: u64) -> bool {
    on_grid(period, k)
}

pub(super) fn check(period: u32) -> Result<(), RuleError> {
    if period == 0 {
        return Err(RuleError {
            field: "trigger.period",
            message: "must be ≥ 1, found 0".to_owned(),
        });
    }
    Ok(())
}
