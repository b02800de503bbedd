//! Checks of an explicit stress (a dense Ω from the file, or edge weights) against the
//! paper's conditions; in their own file to keep `stress.rs` short.

use nalgebra::DMatrix;

use super::error::StressError;
use super::evaluate::evaluate_weights;
use super::problem::{
    centered, check_finite, configuration_spans, diagonal_of, normalized, validate, CHECK_TOL,
};
use super::result::StressDesign;
use super::sparse;

/// Check a given (explicit) Ω against the conditions of the paper: square n×n, finite,
/// symmetric, zero off the edges, Ω·[P 1] = 0 (relative tolerance 1e-9, see
/// [`StressError::NotEquilibrium`]), Ω ⪰ 0 with rank n − dp − 1, Ω_ff nonsingular.
/// Assumption 1 is not part of this check (use [`check_leaders_span`]); without it Ω_ff is
/// singular. Returns the symmetrized Ω and the weights read from it (w_ij = −Ω_ij per edge).
pub fn check_stress(
    omega: &DMatrix<f64>,
    positions: &DMatrix<f64>,
    edges: &[(usize, usize)],
    leaders: &[usize],
) -> Result<StressDesign, StressError> {
    let prob = validate(positions, edges, leaders)?;
    let n = prob.n;
    if omega.shape() != (n, n) {
        return Err(StressError::ShapeMismatch {
            reason: format!(
                "omega is {}×{} but positions has {n} rows (expected {n}×{n})",
                omega.nrows(),
                omega.ncols()
            ),
        });
    }
    check_finite("omega", omega)?;
    configuration_spans(positions)?;

    let amax = omega.amax();
    let entry_tol = CHECK_TOL * amax;
    let mut is_edge = vec![false; n * n];
    for &(i, j) in &prob.edges {
        is_edge[i * n + j] = true;
        is_edge[j * n + i] = true;
    }
    for i in 0..n {
        for j in (i + 1)..n {
            let (a_ij, a_ji) = (omega[(i, j)], omega[(j, i)]);
            if (a_ij - a_ji).abs() > entry_tol {
                return Err(StressError::NotSymmetric { i, j, a_ij, a_ji });
            }
        }
    }
    for i in 0..n {
        for j in 0..n {
            if i != j && !is_edge[i * n + j] && omega[(i, j)].abs() > entry_tol {
                return Err(StressError::NonzeroOffEdge {
                    i,
                    j,
                    value: omega[(i, j)],
                });
            }
        }
    }
    let sym = omega * 0.5 + omega.transpose() * 0.5;

    // Ω·[P 1] = 0, judged separately for the (centered) positions and the ones column; the
    // relative residual does not depend on the scale of Ω or P, so both are normalized first.
    let scaled = if amax > 0.0 { &sym / amax } else { sym.clone() };
    let omega_norm = scaled.norm();
    if omega_norm > 0.0 {
        let (pc, _) = centered(&normalized(positions));
        let pc_norm = pc.norm();
        let res_p = (&scaled * &pc).norm() / (omega_norm * pc_norm);
        let ones = nalgebra::DVector::from_element(n, 1.0);
        let res_1 = (&scaled * &ones).norm() / (omega_norm * (n as f64).sqrt());
        let residual = res_p.max(res_1);
        if residual.is_nan() || residual > CHECK_TOL {
            return Err(StressError::NotEquilibrium {
                residual,
                tolerance: CHECK_TOL,
            });
        }
    }
    let weights = prob.edges.iter().map(|&(i, j)| -sym[(i, j)]).collect();
    let diag = sym.diagonal().iter().copied().collect();
    evaluate_weights(weights, diag, &prob, positions, false, Some(&sym))
}

/// Check a stress given as edge weights (w_ij = −Ω_ij, one per entry of `edges`, in that
/// order; Ω_ii = Σ_j w_ij) against the same conditions as [`check_stress`]: finite,
/// Ω·[P 1] = 0 (relative tolerance 1e-9), Ω ⪰ 0 with rank n − dp − 1, Ω_ff nonsingular.
/// O(|E|) memory; for n > [`DENSE_MAX_AGENTS`] the sparse checks run (no n×n matrix).
pub fn check_stress_weights(
    weights: &[f64],
    positions: &DMatrix<f64>,
    edges: &[(usize, usize)],
    leaders: &[usize],
) -> Result<StressDesign, StressError> {
    let prob = validate(positions, edges, leaders)?;
    if weights.len() != prob.edges.len() {
        return Err(StressError::WeightCount {
            weights: weights.len(),
            edges: prob.edges.len(),
        });
    }
    if let Some(row) = weights.iter().position(|w| !w.is_finite()) {
        return Err(StressError::NonFinite {
            what: "weights",
            row,
            col: 0,
        });
    }
    configuration_spans(positions)?;
    let diag = diagonal_of(prob.n, &prob.edges, weights);
    let sym = sparse::SymSparse::stress(&prob.edges, weights, &diag);
    let (pc, _) = centered(&normalized(positions));
    let residual = sparse::equilibrium_residual(&sym, &pc);
    if residual.is_nan() || residual > CHECK_TOL {
        return Err(StressError::NotEquilibrium {
            residual,
            tolerance: CHECK_TOL,
        });
    }
    evaluate_weights(weights.to_vec(), diag, &prob, positions, false, None)
}
