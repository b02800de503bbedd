//! The stress matrix Ω of the communication graph and the nominal configuration.
//!
//! Why this exists: every controller of the paper (affine-formation-adaptive-etc, Sec. III)
//! is built on Ω and its follower block Ω_ff, and the target formation of the followers is
//! p_f* = −(Ω_ff⁻¹ Ω_fl ⊗ I_d) p_l* (Remark after Assumption 2). The paper prints only a
//! rounded, slightly asymmetric Ω for Case 1 (eq. (70)) and some eigenvalues for Case 2, so a
//! run has to compute Ω itself from the nominal configuration P(a) and the graph, and must
//! reject a configuration / graph / leader set for which no valid Ω exists, saying which
//! condition fails:
//!
//! * Assumption 1: the leaders' nominal positions affinely span R^d (rank [P_l 1] = d + 1);
//! * Assumption 2: Ω ⪰ 0 with rank(Ω) = n − d − 1;
//! * Remark (affine localizability): Ω_ff is nonsingular (then positive definite).
//!
//! Ω is an *equilibrium stress* matrix (Lin et al. 2015; Zhao 2018): Ω_ij = −w_ij on edges,
//! 0 off edges, Ω_ii = Σ_j w_ij, and Σ_j w_ij (p_i − p_j) = 0 for every agent, i.e.
//! Ω·[P 1] = 0. It is designed as in Zhao 2018 ("Affine formation maneuver control of
//! multiagent systems", IEEE TAC 63(12)): take an orthonormal basis N of the equilibrium
//! stresses and an orthonormal basis Q of range([P 1])^⊥, and maximize the smallest
//! nontrivial eigenvalue λ_min(Qᵀ Ω(N c) Q) over ‖c‖ ≤ 1 (so ‖w‖₂ = 1 at the optimum) — a
//! small SDP solved by our own barrier method (`stress/sdp.rs`).
//!
//! Indices everywhere are 0-based (agent i is row i of `positions`); the paper numbers
//! agents from 1. Cost: n = 100, d = 2 or 3, |E| ≈ 300–400 takes about 0.1–0.2 s in
//! release mode and 10–20 s unoptimized (the `hundred_agents` test prints the time).

mod check;
mod cliques;
mod conditioned;
mod design;
mod error;
mod generic;
mod lanczos;
mod local;
mod sdp;
mod sparse;

use std::collections::BTreeMap;

use nalgebra::DMatrix;

pub use check::{check_stress, check_stress_weights};
pub use conditioned::design_stress_conditioned;
pub use design::{
    Conditioning, StressDesign, StressMethod, DENSE_MAX_AGENTS, SDP_MAX_AGENTS, SPECTRUM_FEW,
    STRESS_METHOD_NAMES,
};
pub use error::{EdgeFault, LeaderFault, StressError};
pub use generic::generic_formation;
pub use local::design_stress_local;

/// Relative threshold on singular values of the equilibrium matrix for the stress null space.
const NULL_SPACE_TOL: f64 = 1e-10;
/// Relative tolerance of the rank, PSD, symmetry, off-edge and equilibrium checks.
const CHECK_TOL: f64 = 1e-9;

/// Validated inputs.
struct Problem {
    n: usize,
    dp: usize,
    /// Edges with i < j, in the caller's order.
    edges: Vec<(usize, usize)>,
    /// Non-leaders, ascending.
    followers: Vec<usize>,
}

fn numerical(reason: String) -> StressError {
    StressError::NumericalFailure { reason }
}

fn check_finite(what: &'static str, m: &DMatrix<f64>) -> Result<(), StressError> {
    for row in 0..m.nrows() {
        for col in 0..m.ncols() {
            if !m[(row, col)].is_finite() {
                return Err(StressError::NonFinite { what, row, col });
            }
        }
    }
    Ok(())
}

fn validate(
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
fn centered(positions: &DMatrix<f64>) -> (DMatrix<f64>, f64) {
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
fn normalized(positions: &DMatrix<f64>) -> DMatrix<f64> {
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
fn affine_rank(positions: &DMatrix<f64>, rows: &[usize]) -> Result<usize, StressError> {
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

fn leaders_span(positions: &DMatrix<f64>, leaders: &[usize]) -> Result<(), StressError> {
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

fn configuration_spans(positions: &DMatrix<f64>) -> Result<(), StressError> {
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
fn omega_from_weights(n: usize, edges: &[(usize, usize)], w: &[f64]) -> DMatrix<f64> {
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
fn equilibrium_matrix(positions: &DMatrix<f64>, edges: &[(usize, usize)]) -> DMatrix<f64> {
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
fn diagonal_of(n: usize, edges: &[(usize, usize)], w: &[f64]) -> Vec<f64> {
    let mut diag = vec![0.0; n];
    for (&(i, j), &wij) in edges.iter().zip(w) {
        diag[i] += wij;
        diag[j] += wij;
    }
    diag
}

/// Orthonormal basis of range([P 1]) for the centered, normalized copy of `positions`.
fn range_of(positions: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, dp) = positions.shape();
    let (pc, _) = centered(&normalized(positions));
    let mut pbar = DMatrix::from_element(n, dp + 1, 1.0 / (n as f64).sqrt());
    pbar.view_mut((0, 0), (n, dp)).copy_from(&pc);
    sdp::range_basis(&pbar)
}

/// The eigen-structure checks shared by the design and the check: Ω ⪰ 0, rank n − d − 1 and
/// Ω_ff nonsingular, for Ω given by the weights on `prob.edges` and `diagonal`. Dense (all
/// eigenvalues) when `dense` or n ≤ [`DENSE_MAX_AGENTS`], sparse otherwise. The dense check
/// uses `explicit` (a given symmetric Ω) when there is one, else builds Ω from the weights.
fn evaluate_weights(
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
fn evaluate_dense(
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

/// Design a stress matrix for the nominal configuration (Zhao 2018).
///
/// `positions` is n×dp (row i = agent i's nominal position, only the position components),
/// `edges` 0-based undirected pairs (any order; duplicates, self-loops and out-of-range
/// indices are rejected), `leaders` 0-based indices. Checks Assumption 1, finds the
/// equilibrium stresses, and returns the unit-norm stress w (‖w‖₂ = 1) maximizing the
/// smallest nontrivial eigenvalue of Ω, with Ω ⪰ 0 of rank n − dp − 1 and Ω_ff ≻ 0, or says
/// which of these cannot hold. Deterministic. If n = dp + 1 (every agent a leader) the only
/// admissible stress is Ω = 0, which is returned.
pub fn design_stress(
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

/// Design a stress with the given method ([`StressMethod::Auto`]: the SDP of
/// [`design_stress`] for n ≤ [`SDP_MAX_AGENTS`], the local method of
/// [`design_stress_local`] above).
pub fn design_stress_with(
    method: StressMethod,
    positions: &DMatrix<f64>,
    edges: &[(usize, usize)],
    leaders: &[usize],
) -> Result<StressDesign, StressError> {
    match method.for_agents(positions.nrows()) {
        StressMethod::Local => design_stress_local(positions, edges, leaders),
        StressMethod::Conditioned => {
            let (mut design, conditioning) = design_stress_conditioned(positions, edges, leaders)?;
            design.conditioning = conditioning;
            Ok(design)
        }
        _ => design_stress(positions, edges, leaders),
    }
}

#[cfg(test)]
mod tests;
