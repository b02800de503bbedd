//! Order statistics of measured samples (latencies): the one place percentiles are
//! taken, so that every figure of the project uses the same rule.
//!
//! The rule: sort ascending, take the element at index round((len − 1)·q), the
//! nearest-rank percentile without interpolation. A whole run's latencies, which
//! grow with its length, go into [`Latencies`] instead: a histogram of fixed size
//! whose percentiles are the same rule's within its resolution.

/// The q-quantile (q in [0, 1]) of the ascending `sorted`; None when empty.
pub fn quantile<T: Copy>(sorted: &[T], q: f64) -> Option<T> {
    if sorted.is_empty() {
        return None;
    }
    let i = ((sorted.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
    Some(sorted[i.min(sorted.len() - 1)])
}

/// The latencies of a whole run (every sample's, at an agent or at the coordinator)
/// in bounded memory: an HDR histogram of µs with two significant digits, so a
/// percentile is within 1 % of the exact one, from 1 µs to an hour (longer ones
/// count as an hour). Why not a `Vec` of every latency: its memory grew with the
/// run, by 8 bytes per sample received (an agent of a 1000-agent swarm at 25
/// ticks/s: about 1.6 MB an hour; the coordinator: about 150 MB), where this stays
/// at about 27 KB.
#[derive(Debug, Clone)]
pub struct Latencies {
    h: hdrhistogram::Histogram<u64>,
}

/// The longest latency told apart, µs (an hour).
const LATENCY_MAX_US: u64 = 3_600_000_000;

impl Default for Latencies {
    fn default() -> Self {
        Latencies::new()
    }
}

impl Latencies {
    pub fn new() -> Latencies {
        Latencies {
            // Bounds and precision are constants that hdrhistogram accepts.
            h: hdrhistogram::Histogram::new_with_bounds(1, LATENCY_MAX_US, 2)
                .expect("valid histogram bounds"),
        }
    }

    /// Counts one latency of `ns`.
    pub fn record_ns(&mut self, ns: u64) {
        let us = (ns / 1000).min(LATENCY_MAX_US);
        // In range once clamped (it would panic otherwise); the count saturates
        // instead of overflowing.
        self.h.saturating_record(us);
    }

    /// How many latencies were counted.
    pub fn len(&self) -> u64 {
        self.h.len()
    }

    pub fn is_empty(&self) -> bool {
        self.h.is_empty()
    }

    /// p50 and p99 in µs: the highest value of the bucket that holds the percentile
    /// (hdrhistogram's rank, which may be one sample from the nearest rank), within
    /// 1 % of the exact nearest-rank percentile of the µs counted; None when empty.
    pub fn p50_p99_us(&self) -> Option<(f64, f64)> {
        if self.h.is_empty() {
            return None;
        }
        let at = |q: f64| self.h.highest_equivalent(self.h.value_at_quantile(q)) as f64;
        Some((at(0.5), at(0.99)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_without_interpolation() {
        let xs: Vec<u64> = (1..=100).collect();
        assert_eq!(quantile(&xs, 0.5), Some(51));
        assert_eq!(quantile(&xs, 0.99), Some(99));
        assert_eq!(quantile(&xs, 1.0), Some(100));
        assert_eq!(quantile::<u64>(&[], 0.5), None);
    }

    #[test]
    fn latencies_match_the_exact_percentiles_within_one_percent() {
        // A spread like a run's: most near 0.5 ms, a tail to 50 ms.
        let exact: Vec<u64> = (0..20_000u64)
            .map(|i| {
                let x = (i * 7919) % 20_000;
                if x < 19_000 {
                    300_000 + x * 50
                } else {
                    2_000_000 + (x - 19_000) * 48_000
                }
            })
            .collect();
        let mut h = Latencies::new();
        for &ns in &exact {
            h.record_ns(ns);
        }
        assert_eq!(h.len(), exact.len() as u64);
        let (p50, p99) = h.p50_p99_us().unwrap();
        // The exact rule on the whole µs the histogram counts.
        let mut us: Vec<u64> = exact.iter().map(|&ns| ns / 1000).collect();
        us.sort_unstable();
        let (e50, e99) = (
            quantile(&us, 0.5).unwrap() as f64,
            quantile(&us, 0.99).unwrap() as f64,
        );
        for (got, want) in [(p50, e50), (p99, e99)] {
            assert!(
                (got - want).abs() <= want * 0.01,
                "histogram {got} µs against exact {want} µs"
            );
        }
    }

    #[test]
    fn latencies_empty_tiny_and_beyond_an_hour() {
        let mut h = Latencies::new();
        assert!(h.is_empty());
        assert_eq!(h.p50_p99_us(), None);
        h.record_ns(0);
        h.record_ns(999);
        assert_eq!(h.p50_p99_us(), Some((0.0, 0.0)));
        let mut h = Latencies::new();
        h.record_ns(u64::MAX);
        let (p50, _) = h.p50_p99_us().unwrap();
        assert!(p50 >= LATENCY_MAX_US as f64 && p50 <= LATENCY_MAX_US as f64 * 1.01);
    }
}
