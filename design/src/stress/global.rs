//! `sdp`: the global stress of Zhao 2018 — the unit-norm equilibrium stress with the
//! largest smallest nontrivial eigenvalue, by the barrier method of `sdp.rs` on every
//! equilibrium stress of the graph. Dense and cubic per Newton step: the method for
//! small swarms (the paper's cases).

use nalgebra::DMatrix;

use super::error::StressError;
use super::evaluate::evaluate_weights;
use super::problem::{
    centered, diagonal_of, equilibrium_matrix, leaders_span, normalized, numerical, validate,
    NULL_SPACE_TOL,
};
use super::result::StressDesign;
use super::sdp;

/// The method's name in `formation.stress_method`.
pub const NAME: &str = "sdp";
/// One line for the README and error messages.
pub const HELP: &str = "Zhao 2018's max-λ_min SDP over every equilibrium stress; dense, small n";

/// Design a stress matrix for the nominal configuration (Zhao 2018).
///
/// `positions` is n×dp (row i = agent i's nominal position, only the position components),
/// `edges` 0-based undirected pairs (any order; duplicates, self-loops and out-of-range
/// indices are rejected), `leaders` 0-based indices. Checks Assumption 1, finds the
/// equilibrium stresses, and returns the unit-norm stress w (‖w‖₂ = 1) maximizing the
/// smallest nontrivial eigenvalue of Ω, with Ω ⪰ 0 of rank n − dp − 1 and Ω_ff ≻ 0, or says
/// which of these cannot hold. Deterministic. If n = dp + 1 (every agent a leader) the only
/// admissible stress is Ω = 0, which is returned.
pub fn design(
    positions: &DMatrix<f64>,
    edges: &[(usize, usize)],
    leaders: &[usize],
) -> Result<StressDesign, StressError> {
    let prob = validate(positions, edges, leaders)?;
    leaders_span(positions, leaders)?;
    let (n, dp, m) = (prob.n, prob.dp, prob.edges.len());
    let r = n - dp - 1; // n ≥ #leaders ≥ dp + 1
    if r == 0 {
        let w = vec![0.0; m];
        let diag = vec![0.0; n];
        return evaluate_weights(w, diag, &prob, positions, true, None);
    }

    // Work in a centered, unit-RMS copy of P: stresses and range([P 1]) are unchanged.
    let (mut pc, rms) = centered(&normalized(positions));
    pc /= rms;

    // 1. Equilibrium stresses: orthonormal basis N (|E| × k) of ker M.
    let eq = equilibrium_matrix(&pc, &prob.edges);
    let basis = sdp::null_space(&eq, NULL_SPACE_TOL).map_err(numerical)?;
    if basis.ncols() == 0 {
        return Err(StressError::NoStress);
    }

    // 2. An orthonormal basis of range([P 1]) = ker Ω (Assumption 2); the nontrivial
    //    eigenvalues of Ω are those of Qᵀ Ω Q on its complement.
    let mut pbar = DMatrix::from_element(n, dp + 1, 1.0 / (n as f64).sqrt());
    pbar.view_mut((0, 0), (n, dp)).copy_from(&pc);
    let range = sdp::range_basis(&pbar);

    // 3. max λ_min(Σ c_l S_l) over ‖c‖ ≤ 1 (barrier method), w = N c/‖N c‖.
    let problem = sdp::StressSdp::new(n, &prob.edges, &basis, &range);
    let solution = problem.solve();
    let w_raw = &basis * &solution.c;
    let norm = w_raw.norm();
    let no_psd = |hint: &nalgebra::DVector<f64>| StressError::NoPsdStress {
        best_lambda: problem.best_unit_lambda(hint).unwrap_or(0.0),
        expected_rank: r,
    };
    if sdp::not_above(norm, 1e-12) || sdp::not_above(solution.t, 0.0) {
        return Err(no_psd(&solution.c));
    }
    let weights: Vec<f64> = w_raw.iter().map(|&v| v / norm).collect();
    let diag = diagonal_of(n, &prob.edges, &weights);
    match evaluate_weights(weights, diag, &prob, positions, true, None) {
        Err(StressError::NotPsd { .. } | StressError::WrongRank { .. }) => Err(no_psd(&solution.c)),
        other => other,
    }
}

/// The same, under its old name (tests and the generator use it).
pub fn design_stress(
    positions: &DMatrix<f64>,
    edges: &[(usize, usize)],
    leaders: &[usize],
) -> Result<StressDesign, StressError> {
    design(positions, edges, leaders)
}
