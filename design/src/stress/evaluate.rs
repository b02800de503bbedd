//! The eigen-structure checks every design and every given stress passes: Ω ⪰ 0,
//! rank n − d − 1, Ω_ff nonsingular, with the spectrum summary a design reports —
//! dense for small n, sparse (`sparse.rs`) for large n.

use nalgebra::DMatrix;

use super::error::StressError;
use super::problem::{numerical, omega_from_weights, range_of, Problem, CHECK_TOL};
use super::result::{StressDesign, DENSE_MAX_AGENTS};
use super::{sdp, sparse};

/// The eigen-structure checks shared by the design and the check: Ω ⪰ 0, rank n − d − 1 and
/// Ω_ff nonsingular, for Ω given by the weights on `prob.edges` and `diagonal`. Dense (all
/// eigenvalues) when `dense` or n ≤ [`DENSE_MAX_AGENTS`], sparse otherwise. The dense check
/// uses `explicit` (a given symmetric Ω) when there is one, else builds Ω from the weights.
pub(super) fn evaluate_weights(
    weights: Vec<f64>,
    diagonal: Vec<f64>,
    prob: &Problem,
    positions: &DMatrix<f64>,
    dense: bool,
    explicit: Option<&DMatrix<f64>>,
) -> Result<StressDesign, StressError> {
    let expected = prob.n - prob.dp - 1;
    let (eigenvalues, omega_ff_eigenvalues, rank) = if dense || prob.n <= DENSE_MAX_AGENTS {
        match explicit {
            Some(omega) => evaluate_dense(omega, prob, expected)?,
            None => {
                let mut omega = omega_from_weights(prob.n, &prob.edges, &weights);
                for (i, &v) in diagonal.iter().enumerate() {
                    omega[(i, i)] = v;
                }
                evaluate_dense(&omega, prob, expected)?
            }
        }
    } else {
        let sym = sparse::SymSparse::stress(&prob.edges, &weights, &diagonal);
        let check = sparse::evaluate(&sym, &prob.followers, &range_of(positions), expected)?;
        (check.eigenvalues, check.omega_ff_eigenvalues, check.rank)
    };
    Ok(StressDesign {
        weights,
        eigenvalues,
        omega_ff_eigenvalues,
        spectrum_complete: dense || prob.n <= DENSE_MAX_AGENTS,
        rank,
        n: prob.n,
        edges: prob.edges.clone(),
        diagonal,
        conditioning: None,
    })
}

/// Dense eigen-structure checks of the symmetric `omega`: all eigenvalues of Ω and Ω_ff
/// and the rank.
pub(super) fn evaluate_dense(
    omega: &DMatrix<f64>,
    prob: &Problem,
    expected: usize,
) -> Result<(Vec<f64>, Vec<f64>, usize), StressError> {
    let eigenvalues = sdp::sym_eigenvalues(omega).map_err(numerical)?;
    let max_abs = eigenvalues.iter().fold(0.0_f64, |a, &v| a.max(v.abs()));
    let tol = CHECK_TOL * max_abs;
    let min_eig = eigenvalues.first().copied().unwrap_or(0.0);
    if min_eig < -tol {
        return Err(StressError::NotPsd { min_eig });
    }
    let rank = eigenvalues.iter().filter(|&&v| v > tol).count();
    // Ω_ff is judged before the rank: a follower whose edges carry no stress makes
    // both fail, and "the followers cannot be localized" is the better explanation.
    let f = &prob.followers;
    let omega_ff = DMatrix::from_fn(f.len(), f.len(), |a, b| omega[(f[a], f[b])]);
    let omega_ff_eigenvalues = sdp::sym_eigenvalues(&omega_ff).map_err(numerical)?;
    if let Some(&min_ff) = omega_ff_eigenvalues.first() {
        if sdp::not_above(min_ff, tol) {
            return Err(StressError::SingularOmegaFf {
                min_eig: min_ff,
                max_eig: max_abs,
            });
        }
    }
    if rank != expected {
        return Err(StressError::WrongRank { rank, expected });
    }
    Ok((eigenvalues, omega_ff_eigenvalues, rank))
}
