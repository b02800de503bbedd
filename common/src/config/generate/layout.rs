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

use super::GenerateError;
use crate::design::stress::check_leaders_span;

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
}

impl LeaderPlacement {
    pub fn name(self) -> &'static str {
        match self {
            LeaderPlacement::Hull => "hull",
            LeaderPlacement::Corners => "corners",
            LeaderPlacement::Random => "random",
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
    let ids: Vec<usize> = (0..leaders).collect();
    check_leaders_span(&positions, &ids).map_err(|source| GenerateError::LeadersNotSpanning {
        placement: placement.name(),
        reason: source,
    })?;
    Ok(positions)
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
    fn every_placement_spans() {
        for dim in [2, 3] {
            for placement in [
                LeaderPlacement::Hull,
                LeaderPlacement::Corners,
                LeaderPlacement::Random,
            ] {
                let mut rng = ChaCha8Rng::seed_from_u64(3);
                let p = layout(50, dim, dim + 1, placement, 10.0, &mut rng).unwrap();
                assert_eq!(p.shape(), (50, dim));
                assert!(p.iter().all(|x| x.abs() <= 10.0));
            }
        }
    }
}
