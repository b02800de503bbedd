//! The seeded plan of faults: when each fault strikes and, for a short stop, how long
//! it lasts, for a loss burst how long and how lossy — decided before the run from
//! `--seed`, so that two runs of the same seed aim the same faults at the same times
//! (the victims are drawn from the same seed when each fault strikes, among the
//! agents not already in trouble; a burst has no victim, it is on every link).
//!
//! Times are stratified: a kind at rate r over a window of w minutes gets
//! max(1, round(r·w)) faults, one drawn uniformly in each of as many equal slots, so
//! a short run still sees every kind it asks for and a long one sees the rate.

use std::time::Duration;

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::spec::{FaultKind, FaultRate};

/// A short stop lasts this fraction of the hang timeout, drawn uniformly: even with a
/// heartbeat a third of the hang timeout old when it strikes, the agent is back
/// before the coordinator calls it hung.
pub const SHORT_STOP: (f64, f64) = (0.15, 0.35);
/// A loss burst lasts this long, s, drawn uniformly.
pub const BURST_SECONDS: (f64, f64) = (1.0, 3.0);
/// A loss burst loses a sample with this probability, drawn uniformly.
pub const BURST_LOSS: (f64, f64) = (0.5, 1.0);
/// A short link outage lasts this fraction of the hang timeout (as a short stop:
/// survived); a long one this multiple of it (detected, its host's agents restarted),
/// far under zenoh's 30 s link lease. Link faults alternate, short first.
pub const LINK_SHORT: (f64, f64) = (0.15, 0.35);
pub const LINK_LONG: (f64, f64) = (1.5, 2.0);
/// A killed host daemon is started again after this long, s.
pub const HOST_DOWN: (f64, f64) = (1.0, 3.0);

/// How long after a fault its effects may last beyond the hang timeout's detection:
/// a long link outage (the outage, then TCP's retransmission back-off), a host's
/// downtime. Kept free at the end of a run, before the cool-down.
pub fn extra_tail(kind: FaultKind, hang: Duration) -> Duration {
    match kind {
        FaultKind::Link => hang.mul_f64(LINK_LONG.1) + Duration::from_secs(4),
        FaultKind::Host => Duration::from_secs_f64(HOST_DOWN.1) + Duration::from_secs(2),
        _ => Duration::ZERO,
    }
}

/// One fault of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Planned {
    pub kind: FaultKind,
    /// From the start of the run's instants.
    pub at: Duration,
    /// How long a short stop lasts (`None` for the other kinds).
    pub stop_for: Option<Duration>,
    /// A loss burst's length and probability (`None` for the other kinds).
    pub burst: Option<(Duration, f64)>,
    /// How long a link stays down, or a killed host daemon before it is started
    /// again (`None` for the other kinds).
    pub down_for: Option<Duration>,
}

/// The faults of a run with `rates` between `from` and `to` (since the start), in
/// time order.
pub fn plan(
    rates: &[FaultRate],
    from: Duration,
    to: Duration,
    hang: Duration,
    seed: u64,
) -> Vec<Planned> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let window = to.saturating_sub(from);
    let mut out = Vec::new();
    let mut links = 0;
    for r in rates {
        let count = ((r.per_minute * window.as_secs_f64() / 60.0).round() as usize).max(1);
        let slot = window.as_secs_f64() / count as f64;
        for s in 0..count {
            let at = from.as_secs_f64() + slot * (s as f64 + rng.gen::<f64>());
            let stop_for = (r.kind == FaultKind::Stop)
                .then(|| hang.mul_f64(rng.gen_range(SHORT_STOP.0..SHORT_STOP.1)));
            let burst = (r.kind == FaultKind::Loss).then(|| {
                let secs = rng.gen_range(BURST_SECONDS.0..BURST_SECONDS.1);
                (
                    Duration::from_secs_f64(secs),
                    rng.gen_range(BURST_LOSS.0..BURST_LOSS.1),
                )
            });
            let down_for = match r.kind {
                FaultKind::Link => {
                    links += 1;
                    let (lo, hi) = if links % 2 == 1 {
                        LINK_SHORT
                    } else {
                        LINK_LONG
                    };
                    Some(hang.mul_f64(rng.gen_range(lo..hi)))
                }
                FaultKind::Host => Some(Duration::from_secs_f64(
                    rng.gen_range(HOST_DOWN.0..HOST_DOWN.1),
                )),
                _ => None,
            };
            out.push(Planned {
                kind: r.kind,
                at: Duration::from_secs_f64(at),
                stop_for,
                burst,
                down_for,
            });
        }
    }
    out.sort_by_key(|a| a.at);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_at_least_once_inside_the_window_and_seeded() {
        let rates = [
            FaultRate {
                kind: FaultKind::Kill,
                per_minute: 4.0,
            },
            FaultRate {
                kind: FaultKind::Stop,
                per_minute: 0.1,
            },
        ];
        let (from, to) = (Duration::from_secs(2), Duration::from_secs(32));
        let hang = Duration::from_secs(2);
        let p = plan(&rates, from, to, hang, 7);
        assert_eq!(p.iter().filter(|f| f.kind == FaultKind::Kill).count(), 2);
        assert_eq!(p.iter().filter(|f| f.kind == FaultKind::Stop).count(), 1);
        assert!(p.iter().all(|f| f.at >= from && f.at <= to));
        assert!(p.windows(2).all(|w| w[0].at <= w[1].at));
        let stop = p.iter().find(|f| f.kind == FaultKind::Stop).unwrap();
        assert!(stop.stop_for.unwrap() < hang / 2);
        assert_eq!(p, plan(&rates, from, to, hang, 7));
        assert_ne!(p, plan(&rates, from, to, hang, 8));
        assert!(p.iter().all(|f| f.burst.is_none()));
    }

    #[test]
    fn bursts_are_drawn_with_their_length_and_loss() {
        let rates = [FaultRate {
            kind: FaultKind::Loss,
            per_minute: 6.0,
        }];
        let p = plan(
            &rates,
            Duration::from_secs(3),
            Duration::from_secs(33),
            Duration::from_secs(3),
            7,
        );
        assert_eq!(p.len(), 3);
        for f in &p {
            let (len, loss) = f.burst.expect("a burst");
            assert!((BURST_SECONDS.0..BURST_SECONDS.1).contains(&len.as_secs_f64()));
            assert!((BURST_LOSS.0..BURST_LOSS.1).contains(&loss));
            assert!(f.stop_for.is_none());
        }
    }

    #[test]
    fn links_alternate_short_and_long_and_hosts_come_back() {
        let rates = [
            FaultRate {
                kind: FaultKind::Link,
                per_minute: 4.0,
            },
            FaultRate {
                kind: FaultKind::Host,
                per_minute: 2.0,
            },
        ];
        let hang = Duration::from_secs(3);
        let p = plan(
            &rates,
            Duration::from_secs(3),
            Duration::from_secs(33),
            hang,
            7,
        );
        let links: Vec<Duration> = p
            .iter()
            .filter(|f| f.kind == FaultKind::Link)
            .map(|f| f.down_for.unwrap())
            .collect();
        assert_eq!(links.len(), 2);
        // Drawn in slot order, short first: the planned times keep that order.
        assert!(links[0] < hang / 2 && links[1] > hang, "{links:?}");
        let host = p.iter().find(|f| f.kind == FaultKind::Host).unwrap();
        let down = host.down_for.unwrap().as_secs_f64();
        assert!((HOST_DOWN.0..HOST_DOWN.1).contains(&down));
        assert!(extra_tail(FaultKind::Link, hang) > hang * 2);
    }
}
