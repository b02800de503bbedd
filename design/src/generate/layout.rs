//! Nominal positions of a generated formation: generic (seeded pseudo-random) points in
//! the box [−E, E]^dim, the leaders first (agents 1..=L in the file).
//!
//! Why this exists: the stress of Assumption 2 needs a *generic* configuration (no three
//! agents on a line by accident), and Assumption 1 needs leaders that affinely span
//! R^dim. Where the leaders sit changes how well they localize the followers, so the
//! placement is a choice ([`LeaderPlacement`]); whatever the choice, the span is checked
//! with [`check_leaders_span`] and a failure is an error, never a silent bad file.

use std::collections::HashSet;

use nalgebra::DMatrix;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::error::GenerateError;
use crate::stress::check_leaders_span;

/// Positions are rounded to this many decimals, so that the file is compact and what is
/// read back is exactly what the graph and the stress were computed on.
const DECIMALS: f64 = 1e6;

/// Where the leaders are put.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LeaderPlacement {
    /// Spread over the boundary of the box (which is the convex hull of the formation,
    /// the followers lying inside): in 2-D at evenly spaced angles (4 leaders are the 4
    /// corners); in 3-D first the corners of the cube (a regular tetrahedron first), then
    /// evenly spread points of the cube's surface.
    Hull,
    /// At corners of the box, at most 2^dim leaders; the first dim + 1 are a corner and
    /// its dim neighbours along the axes.
    Corners,
    /// Drawn like the followers, uniformly in the box.
    Random,
    /// Spread through the formation for conditioning: the first min(leaders, 2^dim)
    /// leaders where [`LeaderPlacement::Hull`] puts them (the box's corners, or three
    /// points 120° apart for three leaders in 2-D), so that the leaders' hull is the
    /// formation's; the other agents drawn uniformly in the box, and the remaining
    /// leaders picked among them by farthest-point sampling, each time the agent
    /// farthest from the leaders picked so far. Assumption 1 needs only dim + 1
    /// leaders, but the
    /// followers' slowest mode (λ_min(Ω_ff)) collapses as the number of hops between a
    /// follower and its nearest leader grows: leaders spread this way keep every
    /// follower within a few hops of one.
    Spread,
}

impl LeaderPlacement {
    pub fn name(self) -> &'static str {
        match self {
            LeaderPlacement::Hull => "hull",
            LeaderPlacement::Corners => "corners",
            LeaderPlacement::Random => "random",
            LeaderPlacement::Spread => "spread",
        }
    }
}

fn round(x: f64) -> f64 {
    // `+ 0.0` turns −0 into +0, so that no "-0.0" is written.
    (x * DECIMALS).round() / DECIMALS + 0.0
}

/// The corners of [−1, 1]^dim, ordered by the number of +1 entries, then lexicographically
/// (so the first dim + 1 are affinely independent).
fn unit_corners(dim: usize) -> Vec<Vec<f64>> {
    let mut bits: Vec<usize> = (0..1usize << dim).collect();
    bits.sort_by_key(|&b| (b.count_ones(), b));
    bits.into_iter()
        .map(|b| {
            (0..dim)
                .map(|a| if b >> a & 1 == 1 { 1.0 } else { -1.0 })
                .collect()
        })
        .collect()
}

/// The point where the ray from the origin along `u` leaves [−1, 1]^dim.
fn onto_box(u: &[f64]) -> Vec<f64> {
    let m = u.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    u.iter().map(|&c| c / m).collect()
}

/// `count` points on the boundary of [−1, 1]^dim, spread out (see [`LeaderPlacement::Hull`]).
fn hull_points(dim: usize, count: usize) -> Vec<Vec<f64>> {
    if dim == 2 {
        return (0..count)
            .map(|k| {
                let t =
                    std::f64::consts::TAU * k as f64 / count as f64 + std::f64::consts::FRAC_PI_4;
                onto_box(&[t.cos(), t.sin()])
            })
            .collect();
    }
    // 3-D: a regular tetrahedron of cube corners, the other four corners, then a
    // Fibonacci spiral (whose directions avoid the diagonals) projected onto the cube.
    let mut points: Vec<Vec<f64>> = vec![
        vec![1.0, 1.0, 1.0],
        vec![1.0, -1.0, -1.0],
        vec![-1.0, 1.0, -1.0],
        vec![-1.0, -1.0, 1.0],
        vec![-1.0, -1.0, -1.0],
        vec![-1.0, 1.0, 1.0],
        vec![1.0, -1.0, 1.0],
        vec![1.0, 1.0, -1.0],
    ];
    points.truncate(count);
    let extra = count.saturating_sub(points.len());
    let golden = std::f64::consts::PI * (3.0 - 5.0f64.sqrt());
    for k in 0..extra {
        let z = 1.0 - 2.0 * (k as f64 + 0.5) / extra as f64;
        let r = (1.0 - z * z).sqrt();
        let t = golden * k as f64 + 0.1;
        points.push(onto_box(&[r * t.cos(), r * t.sin(), z]));
    }
    points
}

/// n×dim nominal positions, rows 0..leaders the leaders. Followers are uniform in the
/// box [−extent, extent]^dim; all coordinates are rounded to 6 decimals and no two
/// agents share a position. Checks Assumption 1 for rows 0..leaders.
pub fn layout(
    agents: usize,
    dim: usize,
    leaders: usize,
    placement: LeaderPlacement,
    extent: f64,
    rng: &mut ChaCha8Rng,
) -> Result<DMatrix<f64>, GenerateError> {
    let fixed: Vec<Vec<f64>> = match placement {
        LeaderPlacement::Hull => hull_points(dim, leaders),
        LeaderPlacement::Spread => hull_points(dim, leaders.min(1 << dim)),
        LeaderPlacement::Corners => {
            let corners = unit_corners(dim);
            if leaders > corners.len() {
                return Err(GenerateError::TooManyCorners {
                    leaders,
                    dim,
                    corners: corners.len(),
                });
            }
            corners.into_iter().take(leaders).collect()
        }
        LeaderPlacement::Random => Vec::new(),
    };
    let mut positions = DMatrix::zeros(agents, dim);
    let mut seen: HashSet<Vec<u64>> = HashSet::with_capacity(agents);
    let mut row = 0;
    for p in &fixed {
        let p: Vec<f64> = p.iter().map(|&c| round(c * extent)).collect();
        seen.insert(p.iter().map(|c| c.to_bits()).collect());
        for (a, &c) in p.iter().enumerate() {
            positions[(row, a)] = c;
        }
        row += 1;
    }
    while row < agents {
        let p: Vec<f64> = (0..dim)
            .map(|_| round(rng.gen_range(-extent..extent)))
            .collect();
        if !seen.insert(p.iter().map(|c| c.to_bits()).collect()) {
            continue;
        }
        for (a, &c) in p.iter().enumerate() {
            positions[(row, a)] = c;
        }
        row += 1;
    }
    if placement == LeaderPlacement::Spread && leaders > fixed.len() {
        let already: Vec<usize> = (0..fixed.len()).collect();
        let picked = spread_from(&positions, &already, leaders);
        positions = leaders_first(&positions, &picked);
    }
    let ids: Vec<usize> = (0..leaders).collect();
    check_leaders_span(&positions, &ids).map_err(|source| GenerateError::LeadersNotSpanning {
        placement: placement.name(),
        reason: source,
    })?;
    Ok(positions)
}

/// `count` rows of `positions` by farthest-point sampling, the row nearest the corner
/// (−E, …, −E) first, in the order picked. Ties go to the lower row.
pub fn farthest_points(positions: &DMatrix<f64>, count: usize) -> Vec<usize> {
    let (n, dim) = positions.shape();
    if count == 0 || n == 0 {
        return Vec::new();
    }
    let corner = |a: usize| -> f64 { (0..dim).map(|c| positions[(a, c)]).sum() };
    let first = (0..n)
        .min_by(|&a, &b| corner(a).total_cmp(&corner(b)).then(a.cmp(&b)))
        .unwrap_or(0);
    spread_from(positions, &[first], count)
}

/// `count` rows of `positions`: the rows `already` (picked first, in order), then by
/// farthest-point sampling, each time the row farthest from those picked so far (see
/// [`LeaderPlacement::Spread`]). Ties go to the lower row.
pub fn spread_from(positions: &DMatrix<f64>, already: &[usize], count: usize) -> Vec<usize> {
    let (n, dim) = positions.shape();
    let count = count.min(n);
    let dist2 = |a: usize, b: usize| -> f64 {
        (0..dim)
            .map(|c| (positions[(a, c)] - positions[(b, c)]).powi(2))
            .sum()
    };
    let mut picked: Vec<usize> = already.iter().copied().take(count).collect();
    if picked.is_empty() {
        return picked;
    }
    let mut nearest: Vec<f64> = (0..n)
        .map(|a| {
            picked
                .iter()
                .map(|&p| dist2(a, p))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    while picked.len() < count {
        let mut best = 0;
        for a in 1..n {
            if nearest[a] > nearest[best] {
                best = a;
            }
        }
        picked.push(best);
        for (a, d) in nearest.iter_mut().enumerate() {
            *d = d.min(dist2(a, best));
        }
    }
    picked
}

/// The rows of `positions` reordered: the rows `first` (in that order), then the
/// others in their order.
fn leaders_first(positions: &DMatrix<f64>, first: &[usize]) -> DMatrix<f64> {
    let (n, dim) = positions.shape();
    let mut is_first = vec![false; n];
    for &r in first {
        is_first[r] = true;
    }
    let order: Vec<usize> = first
        .iter()
        .copied()
        .chain((0..n).filter(|&r| !is_first[r]))
        .collect();
    DMatrix::from_fn(n, dim, |r, c| positions[(order[r], c)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn corners_come_simplex_first() {
        let c = unit_corners(3);
        assert_eq!(c.len(), 8);
        assert_eq!(c[0], vec![-1.0, -1.0, -1.0]);
        for corner in &c[1..4] {
            assert_eq!(corner.iter().filter(|&&x| x > 0.0).count(), 1);
        }
    }

    #[test]
    fn hull_points_lie_on_the_box_boundary() {
        for dim in [2, 3] {
            for count in [dim + 1, 5, 12] {
                let pts = hull_points(dim, count);
                assert_eq!(pts.len(), count);
                for p in pts {
                    let m = p.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
                    assert!((m - 1.0).abs() < 1e-12, "{p:?}");
                }
            }
        }
    }

    #[test]
    fn farthest_points_cover_the_formation() {
        // A 10×10 grid: four spread points are the four corners, then the centre.
        let grid = DMatrix::from_fn(100, 2, |r, c| {
            if c == 0 {
                (r % 10) as f64
            } else {
                (r / 10) as f64
            }
        });
        let picked = farthest_points(&grid, 5);
        assert_eq!(picked[0], 0, "the corner (-E, -E) first");
        assert_eq!(picked[1], 99, "then the opposite corner");
        let mut corners = picked[..4].to_vec();
        corners.sort_unstable();
        assert_eq!(corners, vec![0, 9, 90, 99]);
        let centre = (grid[(picked[4], 0)], grid[(picked[4], 1)]);
        assert!(
            (4.0..=5.0).contains(&centre.0) && (4.0..=5.0).contains(&centre.1),
            "{centre:?}"
        );
        // Every grid point within 3 steps of a leader once 10% are picked.
        let picked = farthest_points(&grid, 10);
        for r in 0..100 {
            let d = picked
                .iter()
                .map(|&l| {
                    ((grid[(r, 0)] - grid[(l, 0)]).powi(2) + (grid[(r, 1)] - grid[(l, 1)]).powi(2))
                        .sqrt()
                })
                .fold(f64::INFINITY, f64::min);
            assert!(d <= 3.0, "point {r} is {d} from the nearest leader");
        }
    }

    #[test]
    fn spread_leaders_come_first_and_are_drawn_points() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let spread = layout(60, 2, 6, LeaderPlacement::Spread, 10.0, &mut rng).unwrap();
        // The four corners first (where `hull` puts four leaders), then two of the
        // drawn agents, picked by farthest-point sampling from the corners.
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let hull = layout(60, 2, 4, LeaderPlacement::Hull, 10.0, &mut rng).unwrap();
        for row in 0..4 {
            assert_eq!(spread.row(row), hull.row(row));
        }
        let picked = spread_from(&hull, &[0, 1, 2, 3], 6);
        for (row, &r) in picked.iter().enumerate() {
            assert_eq!(spread.row(row), hull.row(r));
        }
        let mut a: Vec<Vec<u64>> = hull
            .row_iter()
            .map(|r| r.iter().map(|x| x.to_bits()).collect())
            .collect();
        let mut b: Vec<Vec<u64>> = spread
            .row_iter()
            .map(|r| r.iter().map(|x| x.to_bits()).collect())
            .collect();
        a.sort();
        b.sort();
        assert_eq!(a, b);
    }

    #[test]
    fn every_placement_spans() {
        for dim in [2, 3] {
            for placement in [
                LeaderPlacement::Hull,
                LeaderPlacement::Corners,
                LeaderPlacement::Random,
                LeaderPlacement::Spread,
            ] {
                let mut rng = ChaCha8Rng::seed_from_u64(3);
                let p = layout(50, dim, dim + 1, placement, 10.0, &mut rng).unwrap();
                assert_eq!(p.shape(), (50, dim));
                assert!(p.iter().all(|x| x.abs() <= 10.0));
            }
        }
    }
}
