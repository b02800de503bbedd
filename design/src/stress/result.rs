//! The result of designing or checking a stress ([`StressDesign`]), the conditioned
//! method's figures, and the sizes that choose between dense and sparse work.
//!
//! Why this exists: a swarm of 1000 agents must not carry an n×n matrix or an O(n³)
//! spectrum around. A `StressDesign` therefore stores the stress as edge weights (O(|E|)),
//! the diagonal of Ω, and a spectrum *summary*: all eigenvalues when they were computed
//! densely (small n), otherwise only the few smallest and largest. The dense Ω is built
//! on demand by [`StressDesign::omega`] (O(n²), for printing small swarms and tests).

use nalgebra::DMatrix;

/// How the conditioned method went (`conditioned.rs`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditioning {
    /// cond(Ω_ff) = λ_max/λ_min with every term weighted equally.
    pub initial_condition: f64,
    /// cond(Ω_ff) reached.
    pub condition: f64,
    pub iterations: usize,
    /// Rank-1 clique terms and neighbourhood (SDP) terms.
    pub clique_terms: usize,
    pub neighbourhood_terms: usize,
}

/// Largest n for which [`StressMethod::Auto`] uses the SDP (the paper's cases have n = 10
/// and 7; the SDP takes ~0.05 s at n = 60 in release mode).
pub const SDP_MAX_AGENTS: usize = 60;

/// Largest n for which a stress is checked with dense eigen-decompositions (all n
/// eigenvalues of Ω and Ω_ff are then reported). Above it the sparse checks of
/// `stress/sparse.rs` run (sparse Cholesky, Schur complement, Lanczos), except after the
/// SDP, whose own cost is already cubic, which is always checked densely.
pub const DENSE_MAX_AGENTS: usize = 60;

/// How many of the smallest and of the largest eigenvalues a sparse check reports.
pub const SPECTRUM_FEW: usize = 5;

/// Result of designing or checking a stress.
#[derive(Debug, Clone)]
pub struct StressDesign {
    /// w per edge, in the order of the `edges` argument (designed: ‖w‖₂ = 1); w_ij = −Ω_ij.
    pub weights: Vec<f64>,
    /// Eigenvalues of Ω, ascending. If `spectrum_complete`, all n of them (the first d + 1
    /// are ≈ 0); otherwise the d + 1 trivial ones and the [`SPECTRUM_FEW`] smallest nontrivial
    /// ones, followed by the [`SPECTRUM_FEW`] largest (Lanczos estimates). The first entry is
    /// always λ_min and the last λ_max (for n ≥ 1).
    pub eigenvalues: Vec<f64>,
    /// Eigenvalues of Ω_ff (rows/columns of the non-leaders, ascending agent order),
    /// ascending: all of them if `spectrum_complete`, otherwise the [`SPECTRUM_FEW`] smallest
    /// followed by the [`SPECTRUM_FEW`] largest. Empty when every agent is a leader.
    pub omega_ff_eigenvalues: Vec<f64>,
    /// Whether the two lists above hold every eigenvalue (dense check) or a summary.
    pub spectrum_complete: bool,
    /// Numerical rank of Ω (eigenvalues above 1e-9·λ_max; sparse: n_f + rank of the Schur
    /// complement of Ω_ff).
    pub rank: usize,
    /// Number of agents.
    pub(super) n: usize,
    /// The edges (i < j) in the order of `weights`.
    pub(super) edges: Vec<(usize, usize)>,
    /// Ω_ii (Σ_j w_ij for a designed stress; the given diagonal for an explicit Ω).
    pub(super) diagonal: Vec<f64>,
    /// The conditioned method's figures (None for the other methods).
    pub conditioning: Option<Conditioning>,
}

impl StressDesign {
    /// Number of agents n.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The edges as 0-based pairs (i, j) with i < j, in the order of `weights`.
    pub fn edges(&self) -> &[(usize, usize)] {
        &self.edges
    }

    /// Ω_ii for every agent.
    pub fn diagonal(&self) -> &[f64] {
        &self.diagonal
    }

    /// The dense n×n stress matrix (Ω_ij = −w_ij on edges, 0 off edges, Ω_ii from
    /// [`Self::diagonal`]); O(n²) memory, meant for small swarms, printing and tests.
    pub fn omega(&self) -> DMatrix<f64> {
        let mut omega = DMatrix::zeros(self.n, self.n);
        for (&(i, j), &w) in self.edges.iter().zip(&self.weights) {
            omega[(i, j)] = -w;
            omega[(j, i)] = -w;
        }
        for (i, &v) in self.diagonal.iter().enumerate() {
            omega[(i, i)] = v;
        }
        omega
    }

    /// λ_max(Ω) (0 for an empty spectrum).
    pub fn lambda_max(&self) -> f64 {
        self.eigenvalues.last().copied().unwrap_or(0.0)
    }

    /// λ_min(Ω_ff), `None` without followers.
    pub fn omega_ff_min(&self) -> Option<f64> {
        self.omega_ff_eigenvalues.first().copied()
    }

    /// λ_max(Ω_ff), `None` without followers.
    pub fn omega_ff_max(&self) -> Option<f64> {
        self.omega_ff_eigenvalues.last().copied()
    }

    /// The same stress times `s` > 0: weights, diagonal and every eigenvalue scale; the
    /// rank, the kernel and the formation do not.
    pub fn scaled(&self, s: f64) -> StressDesign {
        let times = |xs: &[f64]| xs.iter().map(|x| x * s).collect::<Vec<f64>>();
        StressDesign {
            weights: times(&self.weights),
            eigenvalues: times(&self.eigenvalues),
            omega_ff_eigenvalues: times(&self.omega_ff_eigenvalues),
            diagonal: times(&self.diagonal),
            ..self.clone()
        }
    }

    /// Condition number λ_max(Ω_ff)/λ_min(Ω_ff), `None` without followers.
    pub fn omega_ff_condition(&self) -> Option<f64> {
        Some(self.omega_ff_max()? / self.omega_ff_min()?)
    }
}
