//! Axis ranges that survive any data: finite bounds with padding, a non-zero span
//! when all values are equal, equal-aspect ranges for the formation plots, decades
//! for log scales, and thinning of long curves.

use std::ops::Range;

use super::style::LOG_FLOOR;

/// Finite bounds of `values`, if any value is finite.
pub fn bounds(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A linear range around `b` (or `default` without data), padded by `pad` of its
/// span on each side and never of zero width.
pub fn linear(b: Option<(f64, f64)>, pad: f64, default: (f64, f64)) -> Range<f64> {
    let (lo, hi) = b.unwrap_or(default);
    let (lo, hi) = widen(lo, hi);
    let p = (hi - lo) * pad;
    (lo - p)..(hi + p)
}

/// `[lo, hi]` made of non-zero width: ±1 around 0, ±10 % around other values.
pub fn widen(lo: f64, hi: f64) -> (f64, f64) {
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if span > 1e-12 * scale.max(1e-300) && span.is_finite() {
        return (lo, hi);
    }
    let h = if scale > 0.0 { 0.1 * scale } else { 1.0 };
    (lo - h, hi + h)
}

/// A range from 0 to above the largest value (bar charts), at least [0, 1].
pub fn from_zero(max: f64, headroom: f64) -> Range<f64> {
    let m = if max.is_finite() && max > 0.0 {
        max
    } else {
        1.0
    };
    0.0..(m * (1.0 + headroom)).max(1.0)
}

/// Widens `x` or `y` so that one data unit has the same length in pixels on both
/// axes of a `w`×`h` pixel plot.
pub fn equal_aspect(x: Range<f64>, y: Range<f64>, w: u32, h: u32) -> (Range<f64>, Range<f64>) {
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let (dx, dy) = (x.end - x.start, y.end - y.start);
    if !(dx > 0.0 && dy > 0.0) {
        return (x, y);
    }
    let units_per_px = (dx / w).max(dy / h);
    let (cx, cy) = ((x.start + x.end) / 2.0, (y.start + y.end) / 2.0);
    let (hx, hy) = (units_per_px * w / 2.0, units_per_px * h / 2.0);
    ((cx - hx)..(cx + hx), (cy - hy)..(cy + hy))
}

/// The value drawn on a log axis: log₁₀ of `v` clamped to the floor; `None` for NaN.
pub fn log10(v: f64) -> Option<f64> {
    if v.is_nan() {
        return None;
    }
    if v == f64::INFINITY {
        return Some(f64::MAX.log10());
    }
    Some(v.max(LOG_FLOOR).log10())
}

/// Decades `[10^lo, 10^hi]` (as exponents) that hold the positive values of `values`,
/// at least one decade wide, at most `max_decades` below the top.
pub fn decades(values: impl IntoIterator<Item = f64>, max_decades: i32) -> Range<f64> {
    let b = bounds(
        values
            .into_iter()
            .filter(|v| *v > 0.0 && v.is_finite())
            .map(|v| v.max(LOG_FLOOR).log10()),
    );
    let (lo, hi) = match b {
        Some((lo, hi)) => (lo.floor(), hi.ceil()),
        None => (-3.0, 1.0),
    };
    let hi = if hi <= lo { lo + 1.0 } else { hi };
    let lo = lo.max(hi - f64::from(max_decades.max(1)));
    lo..hi
}

/// Keeps at most about `max` points of `points`, evenly spaced, the last included.
pub fn thin<T: Copy>(points: &[T], max: usize) -> Vec<T> {
    let max = max.max(2);
    if points.len() <= max {
        return points.to_vec();
    }
    let stride = points.len().div_ceil(max);
    let mut out: Vec<T> = points.iter().step_by(stride).copied().collect();
    let last_taken = (points.len() - 1) / stride * stride;
    if last_taken != points.len() - 1 {
        if let Some(&last) = points.last() {
            out.push(last);
        }
    }
    out
}

/// Splits a curve at its non-finite points into drawable runs.
pub fn runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            cur.push((x, y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Splits a drawable run where it turns back sharply on screen.
///
/// The bitmap backend draws a line wider than one pixel as one polygon with mitred
/// joins; where a path turns back on itself (a jump at a target switch, a zigzag of
/// noise) the inner mitre shoots far off the curve. Cutting the path at every turn
/// of more than about 100° (on the pixels `px` of `points`, duplicates skipped)
/// leaves only joins the backend draws well.
pub fn unkinked(points: &[(f64, f64)], px: &[(i32, i32)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut last: Option<(i32, i32)> = None;
    let mut dir: Option<(f64, f64)> = None;
    for (&p, &q) in points.iter().zip(px) {
        let Some(l) = last else {
            cur.push(p);
            last = Some(q);
            continue;
        };
        if q == l {
            continue;
        }
        let e = (f64::from(q.0 - l.0), f64::from(q.1 - l.1));
        if let Some(d) = dir {
            let cos = (d.0 * e.0 + d.1 * e.1)
                / ((d.0 * d.0 + d.1 * d.1).sqrt() * (e.0 * e.0 + e.1 * e.1).sqrt());
            if cos < -0.17 {
                let joint = cur.last().copied();
                if cur.len() > 1 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
                cur.extend(joint);
            }
        }
        cur.push(p);
        last = Some(q);
        dir = Some(e);
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// `v` limited to `r` (so nothing is drawn outside the plot).
pub fn clamp(v: f64, r: &Range<f64>) -> f64 {
    v.max(r.start).min(r.end)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_never_collapse() {
        assert_eq!(widen(0.0, 0.0), (-1.0, 1.0));
        let (lo, hi) = widen(5.0, 5.0);
        assert!(lo < 5.0 && hi > 5.0);
        let r = linear(None, 0.05, (0.0, 1.0));
        assert!(r.end > r.start);
        let r = linear(bounds([f64::NAN, f64::INFINITY]), 0.05, (0.0, 1.0));
        assert!(r.end > r.start);
    }

    #[test]
    fn decades_of_odd_values() {
        let d = decades([0.0, -1.0, f64::NAN], 14);
        assert!(d.end > d.start);
        // Tiny values stop at the floor; wide spans are cut to `max_decades`.
        let d = decades([1e-300, 10.0], 14);
        assert_eq!(d, -12.0..1.0);
        let d = decades([1e-11, 1e5], 10);
        assert_eq!(d, -5.0..5.0);
        let d = decades([1.0, 1.0], 14);
        assert_eq!(d, 0.0..1.0);
        assert_eq!(log10(0.0), Some(-12.0));
        assert_eq!(log10(f64::NAN), None);
    }

    #[test]
    fn aspect_is_equal() {
        let (x, y) = equal_aspect(0.0..10.0, 0.0..1.0, 200, 100);
        assert!(((x.end - x.start) / 200.0 - (y.end - y.start) / 100.0).abs() < 1e-12);
    }

    #[test]
    fn thinning_keeps_ends() {
        let v: Vec<usize> = (0..1001).collect();
        let t = thin(&v, 100);
        assert_eq!(t.first(), Some(&0));
        assert_eq!(t.last(), Some(&1000));
        assert!(t.len() <= 102);
        assert_eq!(runs(&[(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0)]).len(), 2);
    }

    #[test]
    fn sharp_turns_are_cut() {
        // Down, then straight back up: two runs sharing the turning point.
        let pts = [(0.0, 0.0), (1.0, 1.0), (2.0, 2.0), (2.0, 0.0)];
        let px = [(0, 0), (10, 10), (20, 20), (20, 0)];
        let r = unkinked(&pts, &px);
        assert_eq!(
            r,
            vec![
                vec![(0.0, 0.0), (1.0, 1.0), (2.0, 2.0)],
                vec![(2.0, 2.0), (2.0, 0.0)]
            ]
        );
        // A gentle bend and repeated pixels stay one run.
        let pts = [(0.0, 0.0), (0.5, 0.0), (1.0, 0.0), (2.0, 1.0)];
        let px = [(0, 0), (0, 0), (10, 0), (20, 10)];
        assert_eq!(unkinked(&pts, &px).len(), 1);
    }
}
