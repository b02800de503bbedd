//! Error types of the stress design and check (`StressError` and the per-entry faults), in
//! their own file to keep `stress.rs` short; re-exported from `design::stress`.

use std::fmt;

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
    /// `weights` (the stress as edge weights) does not have one entry per edge.
    #[error("the stress has {weights} edge weights but there are {edges} edges")]
    WeightCount { weights: usize, edges: usize },
    /// The local method: no closed neighbourhood of the graph admits a PSD stress.
    #[error(
        "the local stress method found no stress: none of the {agents} closed neighbourhoods \
         (an agent, its neighbours and the edges among them) admits a positive semidefinite \
         equilibrium stress of full local rank; the graph is too sparse (e.g. a tree, or \
         neighbourhoods of at most d + 1 agents)"
    )]
    NoLocalStress { agents: usize },
    /// The local method: some agents carry no stress on any of their edges.
    #[error(
        "the local stress method leaves {count} agent(s) with no stress on any edge (0-based, \
         first ones: {first:?}): no closed neighbourhood containing them admits a positive \
         semidefinite stress, so Ω_ff is singular or rank(Ω) < n−d−1 (an agent needs at \
         least d + 1 neighbours, and neighbourhoods that are not rigid carry no stress)"
    )]
    UnstressedAgents { count: usize, first: Vec<usize> },
    /// The local method: the sum of the local stresses fails a condition of Assumption 2.
    #[error(
        "the local stress method found no valid stress ({without} of {agents} closed \
         neighbourhoods carry no stress): {source}"
    )]
    LocalStressFails {
        without: usize,
        agents: usize,
        source: Box<StressError>,
    },
    /// A decomposition did not converge (not expected for finite input).
    #[error("numerical failure in the stress design: {reason}")]
    NumericalFailure { reason: String },
}
