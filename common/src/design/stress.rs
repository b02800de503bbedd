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

mod sdp;

use std::collections::BTreeMap;
use std::fmt;

use nalgebra::DMatrix;

/// Relative threshold on singular values of the equilibrium matrix for the stress null space.
const NULL_SPACE_TOL: f64 = 1e-10;
/// Relative tolerance of the rank, PSD, symmetry, off-edge and equilibrium checks.
const CHECK_TOL: f64 = 1e-9;

/// What is wrong with one entry of `edges`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeFault {
    /// Both ends are the same agent.
    SelfLoop,
    /// An end is not a row of `positions` (there are `n` agents).
    OutOfRange { n: usize },
    /// The same undirected pair already appears at `edges[first]`.
    Duplicate { first: usize },
}

impl fmt::Display for EdgeFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EdgeFault::SelfLoop => write!(f, "self-loop"),
            EdgeFault::OutOfRange { n } => {
                write!(f, "agent index out of range (there are {n} agents, 0..{n})")
            }
            EdgeFault::Duplicate { first } => write!(f, "duplicate of edges[{first}]"),
        }
    }
}

/// What is wrong with one entry of `leaders`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LeaderFault {
    /// Not a row of `positions` (there are `n` agents).
    OutOfRange { n: usize },
    /// The same agent already appears at `leaders[first]`.
    Duplicate { first: usize },
}

impl fmt::Display for LeaderFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LeaderFault::OutOfRange { n } => {
                write!(f, "agent index out of range (there are {n} agents, 0..{n})")
            }
            LeaderFault::Duplicate { first } => write!(f, "duplicate of leaders[{first}]"),
        }
    }
}

/// Why a stress matrix could not be designed, or why a given one fails a condition.
///
/// All indices (`index`, `i`, `j`, `row`, agents inside `edge`, ...) are 0-based positions in
/// the data passed in: rows of `positions`/`omega`, entries of `edges`/`leaders`. A caller
/// showing them to a person adds 1 (the paper numbers agents from 1), e.g. `BadEdge { index: 3,
/// .. }` is `formation.edges[3]` in 0-based code. `d` is `positions.ncols()`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StressError {
    /// Matrix dimensions do not fit together (or are empty).
    #[error("shape mismatch: {reason}")]
    ShapeMismatch { reason: String },
    /// An entry of `what` is NaN or infinite.
    #[error("{what}[{row}][{col}] (0-based) is not finite")]
    NonFinite {
        what: &'static str,
        row: usize,
        col: usize,
    },
    /// `edges[index]` is a self-loop, out of range, or a duplicate.
    #[error("edges[{index}] = ({}, {}) (0-based agents) is invalid: {reason}", .edge.0, .edge.1)]
    BadEdge {
        index: usize,
        edge: (usize, usize),
        reason: EdgeFault,
    },
    /// `leaders[index]` is out of range or a duplicate.
    #[error("leaders[{index}] = {agent} (0-based agent) is invalid: {reason}")]
    BadLeader {
        index: usize,
        agent: usize,
        reason: LeaderFault,
    },
    /// Assumption 1 needs at least d + 1 leaders.
    #[error("Assumption 1 needs at least dp+1 = {needed} leaders, found {leaders}")]
    TooFewLeaders { leaders: usize, needed: usize },
    /// Assumption 1: rank [P_l 1] < d + 1.
    #[error(
        "Assumption 1 fails: the leaders' nominal positions do not affinely span R^{} \
         (rank of [P_l 1] is {rank}, needs {needed})",
        .needed.saturating_sub(1)
    )]
    LeadersNotSpanning { rank: usize, needed: usize },
    /// rank [P 1] < d + 1: the nominal configuration lies in a lower-dimensional affine subspace.
    #[error(
        "the nominal configuration does not affinely span R^{} (rank of [P 1] is {rank}, \
         needs {needed})",
        .needed.saturating_sub(1)
    )]
    ConfigurationNotSpanning { rank: usize, needed: usize },
    /// The equilibrium matrix has full column rank.
    #[error("this graph admits no nonzero equilibrium stress for the nominal configuration")]
    NoStress,
    /// Assumption 2 cannot be met: the best unit-norm stress has λ_min ≤ ~0 on range([P 1])^⊥.
    #[error(
        "Assumption 2 fails: this graph admits no positive semidefinite stress of rank \
         n−d−1 = {expected_rank} (best smallest nontrivial eigenvalue found: {best_lambda:.3e})"
    )]
    NoPsdStress {
        best_lambda: f64,
        expected_rank: usize,
    },
    /// λ_min(Ω_ff) is not positive (relative to ‖Ω‖).
    #[error(
        "Ω_ff (the follower block) is singular (smallest eigenvalue {min_eig:.3e}, λ_max(Ω) = \
         {max_eig:.3e}): the followers cannot be localized from the leaders; a follower whose \
         edges carry no stress, or leaders that do not affinely span R^d, cause this"
    )]
    SingularOmegaFf { min_eig: f64, max_eig: f64 },
    /// Ω ≠ Ωᵀ beyond the tolerance.
    #[error("Ω is not symmetric: Ω[{i}][{j}] = {a_ij} but Ω[{j}][{i}] = {a_ji} (0-based)")]
    NotSymmetric {
        i: usize,
        j: usize,
        a_ij: f64,
        a_ji: f64,
    },
    /// Ω has a nonzero entry on a pair that is not an edge.
    #[error(
        "Ω[{i}][{j}] = {value} (0-based) but ({i}, {j}) is not an edge; a stress matrix is \
         zero off the edges"
    )]
    NonzeroOffEdge { i: usize, j: usize, value: f64 },
    /// Ω·[P 1] ≠ 0: `residual` = max(‖Ω P_c‖/(‖Ω‖‖P_c‖), ‖Ω 1‖/(‖Ω‖√n)), P_c = centered P.
    #[error(
        "Ω is not an equilibrium stress: Ω·[P 1] ≠ 0 (relative residual {residual:.3e} > \
         {tolerance:.1e})"
    )]
    NotEquilibrium { residual: f64, tolerance: f64 },
    /// Assumption 2: rank(Ω) ≠ n − d − 1.
    #[error("Assumption 2 fails: rank(Ω) = {rank}, expected n−d−1 = {expected}")]
    WrongRank { rank: usize, expected: usize },
    /// Assumption 2: Ω has a negative eigenvalue.
    #[error(
        "Assumption 2 fails: Ω is not positive semidefinite (smallest eigenvalue {min_eig:.3e})"
    )]
    NotPsd { min_eig: f64 },
    /// A decomposition did not converge (not expected for finite input).
    #[error("numerical failure in the stress design: {reason}")]
    NumericalFailure { reason: String },
}

/// Result of designing or checking a stress.
#[derive(Debug, Clone)]
pub struct StressDesign {
    /// n×n stress matrix: Ω_ij = −w_ij on edges, 0 off edges, Ω_ii = Σ_j w_ij (symmetric).
    pub omega: DMatrix<f64>,
    /// w per edge, in the order of the `edges` argument (designed: ‖w‖₂ = 1).
    pub weights: Vec<f64>,
    /// All n eigenvalues of Ω, ascending (the first d + 1 are ≈ 0).
    pub eigenvalues: Vec<f64>,
    /// Eigenvalues of Ω_ff (rows/columns of the non-leaders, ascending agent order), ascending.
    pub omega_ff_eigenvalues: Vec<f64>,
    /// Numerical rank of Ω (eigenvalues above 1e-9·λ_max).
    pub rank: usize,
}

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

/// Eigen-structure checks shared by the design and the check: Ω ⪰ 0, rank n − d − 1 and
/// Ω_ff nonsingular. `omega` must be symmetric.
fn evaluate(
    omega: DMatrix<f64>,
    weights: Vec<f64>,
    prob: &Problem,
) -> Result<StressDesign, StressError> {
    let expected = prob.n - prob.dp - 1;
    let eigenvalues = sdp::sym_eigenvalues(&omega).map_err(numerical)?;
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
    Ok(StressDesign {
        omega,
        weights,
        eigenvalues,
        omega_ff_eigenvalues,
        rank,
    })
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
        let omega = DMatrix::zeros(n, n);
        return evaluate(omega, vec![0.0; m], &prob);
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
    let omega = omega_from_weights(n, &prob.edges, &weights);
    match evaluate(omega, weights, &prob) {
        Err(StressError::NotPsd { .. } | StressError::WrongRank { .. }) => Err(no_psd(&solution.c)),
        other => other,
    }
}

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
    evaluate(sym, weights, &prob)
}

/// Tiny deterministic 64-bit LCG (Knuth's MMIX constants) for [`generic_formation`].
struct Lcg(u64);

impl Lcg {
    fn new(seed: u64) -> Self {
        let mut lcg = Lcg(seed ^ 0x9E37_79B9_7F4A_7C15);
        lcg.next_f64();
        lcg
    }

    /// Uniform in [0, 1).
    fn next_f64(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Barycentric coordinates of `p` in the simplex with vertex rows `simplex` of `positions`.
fn barycentric(positions: &DMatrix<f64>, simplex: &[usize], p: &[f64]) -> Option<Vec<f64>> {
    let dp = p.len();
    let a0 = simplex[0];
    let t = DMatrix::from_fn(dp, dp, |row, col| {
        positions[(simplex[col + 1], row)] - positions[(a0, row)]
    });
    let rhs = nalgebra::DVector::from_fn(dp, |row, _| p[row] - positions[(a0, row)]);
    let beta = t.lu().solve(&rhs)?;
    let mut coords = vec![1.0 - beta.sum()];
    coords.extend(beta.iter().copied());
    coords.iter().all(|v| v.is_finite()).then_some(coords)
}

/// A generic n-agent nominal formation in R^dp and a sparse graph on it, for tests and
/// benchmarks (e.g. the 100-agent benchmark). Deterministic in `seed` (inline LCG).
///
/// Agents 0..=dp are the vertices of the corner simplex {x ≥ −2, Σ(x_a + 2) ≤ 3dp + 1} and
/// form a clique; every later agent v gets a pseudo-random position in [−1, 1]^dp, lies in
/// one simplex of the current stacked triangulation, is joined to its dp + 1 vertices, and
/// splits it into dp + 1 simplices. So |E| = dp(dp+1)/2 + (n − dp − 1)(dp + 1) (294 edges
/// for n = 100, dp = 2; 390 for dp = 3), every agent has ≈ 2(dp + 1) neighbours, and with
/// the first dp + 1 agents as leaders the graph admits a PSD stress of rank n − dp − 1 with
/// Ω_ff ≻ 0: writing p_v = Σ α_va p_a over its simplex, b_v = e_v − Σ α_va e_a satisfies
/// b_vᵀ[P 1] = 0 and b_v b_vᵀ is supported on v's clique, so Ω = Σ_v b_v b_vᵀ is such a
/// stress (Ω_ff = B_fᵀ B_f with B_f unit triangular). Edges are returned as (i, j), i < j.
/// For n ≤ dp + 1 only (part of) the simplex clique is returned; for dp = 0 nothing.
pub fn generic_formation(n: usize, dp: usize, seed: u64) -> (DMatrix<f64>, Vec<(usize, usize)>) {
    let mut positions = DMatrix::zeros(n, dp);
    let mut edges = Vec::new();
    if dp == 0 {
        return (positions, edges);
    }
    let corners = n.min(dp + 1);
    let side = 3.0 * dp as f64 + 1.0;
    for i in 0..corners {
        for a in 0..dp {
            positions[(i, a)] = if i == a + 1 { side - 2.0 } else { -2.0 };
        }
    }
    for i in 0..corners {
        for j in (i + 1)..corners {
            edges.push((i, j));
        }
    }
    let mut simplices: Vec<Vec<usize>> = vec![(0..=dp).collect()];
    let mut rng = Lcg::new(seed);
    for v in (dp + 1)..n {
        let p: Vec<f64> = (0..dp).map(|_| 2.0 * rng.next_f64() - 1.0).collect();
        for (a, &x) in p.iter().enumerate() {
            positions[(v, a)] = x;
        }
        // The simplex containing p: the one with the largest smallest barycentric coordinate.
        let mut best = (0, f64::NEG_INFINITY);
        for (s, simplex) in simplices.iter().enumerate() {
            if let Some(coords) = barycentric(&positions, simplex, &p) {
                let worst = coords.iter().fold(f64::INFINITY, |a, &b| a.min(b));
                if worst > best.1 {
                    best = (s, worst);
                }
            }
        }
        let chosen = simplices[best.0].clone();
        for &a in &chosen {
            edges.push((a, v));
        }
        for slot in 0..chosen.len() {
            let mut split = chosen.clone();
            split[slot] = v;
            if slot == 0 {
                simplices[best.0] = split;
            } else {
                simplices.push(split);
            }
        }
    }
    (positions, edges)
}

#[cfg(test)]
mod tests;
