//! `periodic-event`: periodic event-triggered control (Heemels, Donkers and Teel,
//! 2013): the paper's condition fᵢ(tₖ) > 0 of (5) with (6.x)/(42.x), evaluated only
//! on the sampling grid k = P, 2P, … Between grid instants nothing is sent, so the
//! inter-event time is at least P·dt by construction.

use super::periodic::on_grid;

pub(super) fn fires(period: u32, k: u64, f: impl FnOnce() -> f64) -> bool {
    on_grid(period, k) && f() > 0.0
}
