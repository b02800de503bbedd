//! Order statistics of measured samples (latencies): the one place percentiles are
//! taken, so that every figure of the project uses the same rule.
//!
//! The rule: sort ascending, take the element at index round((len − 1)·q), the
//! nearest-rank percentile without interpolation.

/// The q-quantile (q in [0, 1]) of the ascending `sorted`; None when empty.
pub fn quantile<T: Copy>(sorted: &[T], q: f64) -> Option<T> {
    if sorted.is_empty() {
        return None;
    }
    let i = ((sorted.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
    Some(sorted[i.min(sorted.len() - 1)])
}

/// p50 and p99 of `xs` (ns) in µs, sorting `xs` in place; None when empty.
pub fn p50_p99_us(xs: &mut [u64]) -> Option<(f64, f64)> {
    xs.sort_unstable();
    let at = |q| quantile(xs, q).map(|x| x as f64 / 1e3);
    Some((at(0.5)?, at(0.99)?))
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
        let mut ns = vec![3000, 1000, 2000];
        assert_eq!(p50_p99_us(&mut ns), Some((2.0, 3.0)));
        assert_eq!(p50_p99_us(&mut []), None);
    }
}
