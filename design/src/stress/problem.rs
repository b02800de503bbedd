//! The shared ground of every stress method and check: the validated inputs, the
//! normalizations, the spans of Assumption 1, and the matrices built from weights.
//!
//! Why apart from `stress.rs`: every method and check (`global.rs`, `local.rs`,
//! `conditioned.rs`, `check.rs`) needs these and `stress.rs` dispatches to them; this
//! leaf keeps the imports one way.

use std::collections::BTreeMap;

use nalgebra::DMatrix;

use super::error::{EdgeFault, LeaderFault, StressError};
use super::sdp;

/// Relative threshold on singular values of the equilibrium matrix for the stress null space.
pub(super) const NULL_SPACE_TOL: f64 = 1e-10;
/// Relative tolerance of the rank, PSD, symmetry, off-edge and equilibrium checks.
pub(super) const CHECK_TOL: f64 = 1e-9;

/// Validated inputs.
pub(super) struct Problem {
    pub n: usize,
    pub dp: usize,
    /// Edges with i < j, in the caller's order.
    pub edges: Vec<(usize, usize)>,
    /// Non-leaders, ascending.
    pub followers: Vec<usize>,
}

pub(super) fn numerical(reason: String) -> StressError {
    StressError::NumericalFailure { reason }
}

pub(super) fn check_finite(what: &'static str, m: &DMatrix<f64>) -> Result<(), StressError> {
    for row in 0..m.nrows() {
        for col in 0..m.ncols() {
            if !m[(row, col)].is_finite() {
                return Err(StressError::NonFinite { what, row, col });
            }
        }
    }
    Ok(())
}

pub(super) fn validate(
    positions: &DMatrix<f64>,
    edges: &[(usize, usize)],
    leaders: &[usize],
) -> Result<Problem, StressError> {
    let (n, dp) = positions.shape();
    if n == 0 {
        return Err(StressError::ShapeMismatch {
            reason: "positions has no rows (no agents)".into(),
        });
    }
    if dp == 0 {
        return Err(StressError::ShapeMismatch {
            reason: "positions has no columns (dimension dp must be at least 1)".into(),
        });
    }
    check_finite("positions", positions)?;

    let mut seen: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    let mut normalized = Vec::with_capacity(edges.len());
    for (index, &(a, b)) in edges.iter().enumerate() {
        let bad = |reason| StressError::BadEdge {
            index,
            edge: (a, b),
            reason,
        };
        if a >= n || b >= n {
            return Err(bad(EdgeFault::OutOfRange { n }));
        }
        if a == b {
            return Err(bad(EdgeFault::SelfLoop));
        }
        let key = (a.min(b), a.max(b));
        if let Some(&first) = seen.get(&key) {
            return Err(bad(EdgeFault::Duplicate { first }));
        }
        seen.insert(key, index);
        normalized.push(key);
    }

    let mut leader_at: Vec<Option<usize>> = vec![None; n];
    for (index, &agent) in leaders.iter().enumerate() {
        let bad = |reason| StressError::BadLeader {
            index,
            agent,
            reason,
        };
        match leader_at.get(agent) {
            None => return Err(bad(LeaderFault::OutOfRange { n })),
            Some(Some(first)) => return Err(bad(LeaderFault::Duplicate { first: *first })),
            Some(None) => leader_at[agent] = Some(index),
        }
    }
    let followers = (0..n).filter(|&i| leader_at[i].is_none()).collect();
    Ok(Problem {
        n,
        dp,
        edges: normalized,
        followers,
    })
}

/// P − 1μᵀ (μ = centroid) and the RMS distance to the centroid. `positions` must have
/// entries of moderate size (see [`normalized`]) so that sums do not overflow.
pub(super) fn centered(positions: &DMatrix<f64>) -> (DMatrix<f64>, f64) {
    let (n, dp) = positions.shape();
    let mut pc = positions.clone();
    for col in 0..dp {
        let mean = positions.column(col).sum() / n as f64;
        for row in 0..n {
            pc[(row, col)] -= mean;
        }
    }
    let rms = (pc.norm_squared() / n as f64).sqrt();
    (pc, rms)
}

/// P / max|P|: the same stresses, affine spans and range([P 1]) as P, but with entries in
/// [−1, 1], so that no later sum or norm overflows for finite input (e.g. 1e300).
pub(super) fn normalized(positions: &DMatrix<f64>) -> DMatrix<f64> {
    let amax = positions.amax();
    if amax > 0.0 {
        positions / amax
    } else {
        positions.clone()
    }
}

/// Rank of [P_S 1] for the rows S: 1 + rank of the centered rows, singular values counted
/// above 1e-9·σ_max of the whole centered configuration (so "spanning" is judged at the scale
/// of the formation, not of the subset).
pub(super) fn affine_rank(positions: &DMatrix<f64>, rows: &[usize]) -> Result<usize, StressError> {
    if rows.is_empty() {
        return Ok(0);
    }
    let positions = &normalized(positions);
    let (pc_all, _) = centered(positions);
    let scale = sdp::singular_values(&pc_all)
        .map_err(numerical)?
        .first()
        .copied()
        .unwrap_or(0.0);
    let sub = DMatrix::from_fn(rows.len(), positions.ncols(), |r, c| {
        positions[(rows[r], c)]
    });
    let (sub_c, _) = centered(&sub);
    if sdp::not_above(scale, 0.0) || sub_c.amax() == 0.0 {
        return Ok(1);
    }
    let sigma = sdp::singular_values(&sub_c).map_err(numerical)?;
    Ok(1 + sigma.iter().filter(|&&s| s > CHECK_TOL * scale).count())
}

pub(super) fn leaders_span(positions: &DMatrix<f64>, leaders: &[usize]) -> Result<(), StressError> {
    let needed = positions.ncols() + 1;
    if leaders.len() < needed {
        return Err(StressError::TooFewLeaders {
            leaders: leaders.len(),
            needed,
        });
    }
    let rank = affine_rank(positions, leaders)?;
    if rank < needed {
        return Err(StressError::LeadersNotSpanning { rank, needed });
    }
    Ok(())
}

pub(super) fn configuration_spans(positions: &DMatrix<f64>) -> Result<(), StressError> {
    let needed = positions.ncols() + 1;
    let all: Vec<usize> = (0..positions.nrows()).collect();
    let rank = affine_rank(positions, &all)?;
    if rank < needed {
        return Err(StressError::ConfigurationNotSpanning { rank, needed });
    }
    Ok(())
}

/// Assumption 1 alone: the leaders' nominal positions affinely span R^dp
/// (rank of [P_l 1] = dp + 1). `positions` is n×dp, `leaders` 0-based row indices.
pub fn check_leaders_span(positions: &DMatrix<f64>, leaders: &[usize]) -> Result<(), StressError> {
    validate(positions, &[], leaders)?;
    leaders_span(positions, leaders)
}

/// Stress matrix of the weights `w` on the (validated, i < j) edges.
pub(super) fn omega_from_weights(n: usize, edges: &[(usize, usize)], w: &[f64]) -> DMatrix<f64> {
    let mut omega = DMatrix::zeros(n, n);
    for (&(i, j), &wij) in edges.iter().zip(w) {
        omega[(i, j)] -= wij;
        omega[(j, i)] -= wij;
        omega[(i, i)] += wij;
        omega[(j, j)] += wij;
    }
    omega
}

/// Equilibrium matrix M (n·dp × |E|): column e = (i, j) holds p_i − p_j in block i and
/// p_j − p_i in block j, so M w = 0 ⇔ Σ_j w_ij (p_i − p_j) = 0 ∀ i ⇔ Ω(w)·[P 1] = 0
/// (Ω(w)·1 = 0 holds by construction). Mᵀ is the rigidity matrix.
pub(super) fn equilibrium_matrix(
    positions: &DMatrix<f64>,
    edges: &[(usize, usize)],
) -> DMatrix<f64> {
    let (n, dp) = positions.shape();
    let mut eq = DMatrix::zeros(n * dp, edges.len());
    for (e, &(i, j)) in edges.iter().enumerate() {
        for a in 0..dp {
            let diff = positions[(i, a)] - positions[(j, a)];
            eq[(i * dp + a, e)] = diff;
            eq[(j * dp + a, e)] = -diff;
        }
    }
    eq
}

/// Ω_ii = Σ_j w_ij, accumulated in edge order (bit-identical to [`omega_from_weights`]).
pub(super) fn diagonal_of(n: usize, edges: &[(usize, usize)], w: &[f64]) -> Vec<f64> {
    let mut diag = vec![0.0; n];
    for (&(i, j), &wij) in edges.iter().zip(w) {
        diag[i] += wij;
        diag[j] += wij;
    }
    diag
}

/// Orthonormal basis of range([P 1]) for the centered, normalized copy of `positions`.
pub(super) fn range_of(positions: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, dp) = positions.shape();
    let (pc, _) = centered(&normalized(positions));
    let mut pbar = DMatrix::from_element(n, dp + 1, 1.0 / (n as f64).sqrt());
    pbar.view_mut((0, 0), (n, dp)).copy_from(&pc);
    sdp::range_basis(&pbar)
}
