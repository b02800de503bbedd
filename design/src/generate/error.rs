//! Why no file could be generated: every error names the `coordinator generate` flag
//! that corresponds to the bad option.

use crate::stress::StressError;

/// Why no file could be generated. Messages name the `coordinator generate` flag.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GenerateError {
    #[error("--dim {dim}: only 2 and 3 are supported (the dimension of the positions)")]
    UnsupportedDim { dim: usize },
    #[error(
        "--leaders {leaders}: Assumption 1 needs at least dim + 1 = {needed} leaders to \
         affinely span R^{dim}"
    )]
    TooFewLeaders {
        leaders: usize,
        dim: usize,
        needed: usize,
    },
    #[error("--agents {agents}: needs at least --leaders + 1 = {needed} (at least one follower)")]
    TooFewAgents { agents: usize, needed: usize },
    #[error("--agents {agents}: at most {max} are supported")]
    TooManyAgents { agents: usize, max: usize },
    #[error(
        "--k {k} is too small: in R^{dim} every follower needs at least dim + 1 = {needed} \
         neighbours for a stress (Assumption 2) to exist"
    )]
    KTooSmall { k: usize, dim: usize, needed: usize },
    #[error("--k {k}: must be less than --agents {agents}")]
    KTooLarge { k: usize, agents: usize },
    #[error(
        "--graph delaunay and delaunay-plain are planar-only (--dim 2); for --dim {dim} use \
         --graph knn or --graph stacked"
    )]
    DelaunayPlanarOnly { dim: usize },
    #[error(
        "--leader-placement corners: the box in R^{dim} has {corners} corners but --leaders \
         is {leaders}; use --leader-placement hull or random"
    )]
    TooManyCorners {
        leaders: usize,
        dim: usize,
        corners: usize,
    },
    #[error(
        "--leader-placement {placement} does not apply to --graph stacked, which puts its \
         leaders at the corners of its enclosing simplex (leave the default, hull)"
    )]
    StackedPlacement { placement: &'static str },
    #[error("--leader-placement {placement}: {reason}")]
    LeadersNotSpanning {
        placement: &'static str,
        reason: StressError,
    },
    #[error("{flag} {value}: {reason}")]
    BadNumber {
        flag: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error(
        "--stress dense: at most {max} agents (Ω is written as an n×n matrix), got --agents \
         {agents}; use --stress local"
    )]
    DenseTooLarge { agents: usize, max: usize },
    #[error("--stress dense: {reason}")]
    Stress { reason: StressError },
    #[error("degenerate nominal positions: {reason}")]
    Degenerate { reason: String },
}
