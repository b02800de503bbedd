//! Generated scenario files for formations far larger than the paper's (1,000 agents
//! and more), so that a user can try a big swarm in one command (`coordinator
//! generate`) and the benchmarks have inputs.
//!
//! What is generated: generic nominal positions in R^dim ([`layout`]), leaders that
//! affinely span R^dim (Assumption 1, checked), a graph from a geometric rule
//! ([`graph`]), the agents' dynamics ([`plant`]), and the rest of a scenario file with
//! the same parameters as the paper's cases. The file says `stress_method = "conditioned"`:
//! a dense n×n Ω would be 10⁶ numbers at n = 1,000, so the stress is left to the
//! loader; [`StressOutput::Dense`] designs it here instead, for small n only.
//!
//! Sans-IO: [`generate`] returns the text; writing it is the caller's business. All of
//! it is deterministic in [`GenerateOptions::seed`]. Error messages name the
//! `coordinator generate` flag that corresponds to the bad option.

pub mod graph;
pub mod layout;
pub mod plant;
mod write;

#[cfg(test)]
mod tests;

use std::fmt;

use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::design::stress::{check_leaders_span, design_stress, generic_formation, StressError};

pub use graph::GraphRule;
pub use layout::LeaderPlacement;
pub use plant::Plant;

/// Largest formation the generator accepts (the k-nearest and stacked rules are O(n²)).
pub const MAX_AGENTS: usize = 20_000;
/// Largest formation for which a dense stress is designed and written.
pub const MAX_DENSE_AGENTS: usize = 200;

/// How the stress matrix gets into the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StressOutput {
    /// `stress_method = "conditioned"`: the loader computes Ω; no matrix in the file.
    Local,
    /// Ω designed now (Zhao 2018, as `design_stress`) and written as an n×n `stress`.
    Dense,
}

/// What to generate; field for field the flags of `coordinator generate`.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerateOptions {
    /// Number of agents n (`--agents`).
    pub agents: usize,
    /// Dimension of the positions, 2 or 3 (`--dim`).
    pub dim: usize,
    /// Number of leaders, ≥ dim + 1 (`--leaders`); they are agents 1..=leaders.
    pub leaders: usize,
    /// Where the leaders are (`--leader-placement`).
    pub placement: LeaderPlacement,
    /// Graph rule (`--graph`, `--k`).
    pub graph: GraphRule,
    /// Dynamics (`--plant`).
    pub plant: Plant,
    /// Seed of the positions and of the initial states (`--seed`).
    pub seed: u64,
    /// Followers lie in [−extent, extent]^dim (`--extent`).
    pub extent: f64,
    /// `simulation.duration`, seconds per scenario (`--duration`).
    pub duration: f64,
    /// `--stress`.
    pub stress: StressOutput,
    /// `name` in the file (`--name`; default `generated-<agents>`).
    pub name: Option<String>,
}

impl GenerateOptions {
    /// The defaults of `coordinator generate` for `agents` agents in R^dim:
    /// [`default_leaders`] spread through the formation, Delaunay (with diagonals) in
    /// 2-D and the k = 4·dim nearest in 3-D, double integrators, seed 1, extent 10,
    /// duration 10 s, a designed stress.
    pub fn new(agents: usize, dim: usize) -> Self {
        let graph = if dim == 2 {
            GraphRule::Delaunay
        } else {
            GraphRule::Knn { k: 4 * dim }
        };
        GenerateOptions {
            agents,
            dim,
            leaders: default_leaders(agents, dim, graph),
            placement: default_placement(graph),
            graph,
            plant: Plant::DoubleIntegrator,
            seed: 1,
            extent: 10.0,
            duration: 10.0,
            stress: StressOutput::Local,
            name: None,
        }
    }

    /// The `coordinator generate` flags that reproduce this file.
    pub fn command_line(&self) -> String {
        let mut s = format!(
            "coordinator generate --agents {} --dim {} --leaders {} --leader-placement {} \
             --graph {}",
            self.agents,
            self.dim,
            self.leaders,
            self.placement.name(),
            self.graph.name()
        );
        if let GraphRule::Knn { k } = self.graph {
            s.push_str(&format!(" --k {k}"));
        }
        s.push_str(&format!(
            " --plant {} --seed {} --extent {} --duration {}",
            self.plant.name(),
            self.seed,
            self.extent,
            self.duration
        ));
        if self.stress == StressOutput::Dense {
            s.push_str(" --stress dense");
        }
        s
    }
}

/// The default number of leaders: a tenth of the agents (rounded up), at least the
/// dim + 1 of Assumption 1; dim + 1 on the stacked graph, whose leaders are the corners
/// of its enclosing simplex. Why a tenth: the followers' slowest mode scales with
/// λ_min(Ω_ff), which collapses when a few leaders localize many followers many hops
/// away; with a tenth spread through the formation every follower is within two or
/// three hops of a leader and λ_min(Ω_ff)/λ_max(Ω_ff) no longer falls with n.
pub fn default_leaders(agents: usize, dim: usize, graph: GraphRule) -> usize {
    match graph {
        GraphRule::Stacked => dim + 1,
        _ => agents.div_ceil(10).max(dim + 1),
    }
}

/// The default leader placement: spread through the formation
/// ([`LeaderPlacement::Spread`]), except on the stacked graph (its simplex corners,
/// [`LeaderPlacement::Hull`]).
pub fn default_placement(graph: GraphRule) -> LeaderPlacement {
    match graph {
        GraphRule::Stacked => LeaderPlacement::Hull,
        _ => LeaderPlacement::Spread,
    }
}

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

/// Numbers about a generated formation, for the one-line report.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub agents: usize,
    pub leaders: usize,
    pub dim: usize,
    /// State dimension d.
    pub state_dim: usize,
    pub edges: usize,
    pub mean_degree: f64,
    pub min_degree: usize,
    pub max_degree: usize,
    pub graph: &'static str,
    pub plant: &'static str,
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} agents ({} leaders) in R^{}, {} (d = {}), {} graph: {} edges, degree mean {:.2}, \
             min {}, max {}",
            self.agents,
            self.leaders,
            self.dim,
            self.plant,
            self.state_dim,
            self.graph,
            self.edges,
            self.mean_degree,
            self.min_degree,
            self.max_degree
        )
    }
}

/// A generated formation: the scenario file's text and its summary.
#[derive(Debug, Clone)]
pub struct Generated {
    pub toml: String,
    pub summary: Summary,
    /// n×dim nominal positions (row i is agent i + 1).
    pub positions: DMatrix<f64>,
    /// 0-based edges, i < j, sorted.
    pub edges: Vec<(usize, usize)>,
}

fn check_options(o: &GenerateOptions) -> Result<(), GenerateError> {
    if o.dim != 2 && o.dim != 3 {
        return Err(GenerateError::UnsupportedDim { dim: o.dim });
    }
    let needed = o.dim + 1;
    if o.leaders < needed {
        return Err(GenerateError::TooFewLeaders {
            leaders: o.leaders,
            dim: o.dim,
            needed,
        });
    }
    if o.agents < o.leaders + 1 {
        return Err(GenerateError::TooFewAgents {
            agents: o.agents,
            needed: o.leaders + 1,
        });
    }
    if o.agents > MAX_AGENTS {
        return Err(GenerateError::TooManyAgents {
            agents: o.agents,
            max: MAX_AGENTS,
        });
    }
    if !(o.extent.is_finite() && o.extent > 0.0 && o.extent <= 1e6) {
        return Err(GenerateError::BadNumber {
            flag: "--extent",
            value: o.extent,
            reason: "must be a positive number of at most 1e6",
        });
    }
    if !(o.duration.is_finite() && o.duration >= write::DT && o.duration <= 1e6) {
        return Err(GenerateError::BadNumber {
            flag: "--duration",
            value: o.duration,
            reason: "must be a number of seconds from dt = 0.01 to 1e6",
        });
    }
    match o.graph {
        GraphRule::Delaunay | GraphRule::DelaunayPlain if o.dim != 2 => {
            return Err(GenerateError::DelaunayPlanarOnly { dim: o.dim });
        }
        GraphRule::Knn { k } if k < needed => {
            return Err(GenerateError::KTooSmall {
                k,
                dim: o.dim,
                needed,
            });
        }
        GraphRule::Knn { k } if k >= o.agents => {
            return Err(GenerateError::KTooLarge {
                k,
                agents: o.agents,
            });
        }
        GraphRule::Stacked if o.placement != LeaderPlacement::Hull => {
            return Err(GenerateError::StackedPlacement {
                placement: o.placement.name(),
            });
        }
        _ => {}
    }
    if o.stress == StressOutput::Dense && o.agents > MAX_DENSE_AGENTS {
        return Err(GenerateError::DenseTooLarge {
            agents: o.agents,
            max: MAX_DENSE_AGENTS,
        });
    }
    Ok(())
}

/// Positions and edges of the stacked rule, scaled by `extent` and rounded like the others.
/// Nominal positions (n×dim) and 0-based edges.
type Formation = (DMatrix<f64>, Vec<(usize, usize)>);

fn stacked(o: &GenerateOptions) -> Result<Formation, GenerateError> {
    let (positions, edges) = generic_formation(o.agents, o.dim, o.seed);
    let positions = positions.map(|x| (x * o.extent * 1e6).round() / 1e6 + 0.0);
    let ids: Vec<usize> = (0..o.leaders).collect();
    check_leaders_span(&positions, &ids).map_err(|reason| GenerateError::LeadersNotSpanning {
        placement: o.placement.name(),
        reason,
    })?;
    Ok((positions, edges))
}

/// Generates the scenario file described by `o`.
pub fn generate(o: &GenerateOptions) -> Result<Generated, GenerateError> {
    check_options(o)?;
    let mut rng = ChaCha8Rng::seed_from_u64(o.seed);
    let (positions, mut edges) = match o.graph {
        GraphRule::Stacked => stacked(o)?,
        GraphRule::Delaunay | GraphRule::DelaunayPlain => {
            let p = layout::layout(o.agents, o.dim, o.leaders, o.placement, o.extent, &mut rng)?;
            let e = if o.graph == GraphRule::Delaunay {
                graph::delaunay_with_diagonals(&p)?
            } else {
                graph::delaunay_edges(&p)?
            };
            (p, e)
        }
        GraphRule::Knn { k } => {
            let p = layout::layout(o.agents, o.dim, o.leaders, o.placement, o.extent, &mut rng)?;
            let e = graph::knn_edges(&p, k);
            (p, e)
        }
    };
    graph::ensure_min_degree(&positions, &mut edges, o.leaders..o.agents, o.dim + 1);
    graph::connect(&positions, &mut edges);

    let stress = match o.stress {
        StressOutput::Local => None,
        StressOutput::Dense => {
            let leaders: Vec<usize> = (0..o.leaders).collect();
            let design = design_stress(&positions, &edges, &leaders)
                .map_err(|reason| GenerateError::Stress { reason })?;
            Some(design.weights)
        }
    };
    let deg = graph::degrees(o.agents, &edges);
    let summary = Summary {
        agents: o.agents,
        leaders: o.leaders,
        dim: o.dim,
        state_dim: o.plant.state_dim(o.dim),
        edges: edges.len(),
        mean_degree: 2.0 * edges.len() as f64 / o.agents as f64,
        min_degree: deg.iter().copied().min().unwrap_or(0),
        max_degree: deg.iter().copied().max().unwrap_or(0),
        graph: o.graph.name(),
        plant: o.plant.name(),
    };
    let toml = write::scenario_toml(o, &positions, &edges, stress.as_ref(), &summary);
    Ok(Generated {
        toml,
        summary,
        positions,
        edges,
    })
}

/// A small-benchmark file as before: `n` agents in R² on the stacked graph, the rotating
/// plant, the stress designed and written out (so a loader need not solve for it),
/// extent 1. `n` must be at most [`MAX_DENSE_AGENTS`].
pub fn generic_swarm_toml(n: usize, seed: u64) -> Result<String, GenerateError> {
    let o = GenerateOptions {
        graph: GraphRule::Stacked,
        leaders: default_leaders(n, 2, GraphRule::Stacked),
        placement: default_placement(GraphRule::Stacked),
        plant: Plant::Rotating,
        seed,
        extent: 1.0,
        stress: StressOutput::Dense,
        name: Some(format!("generic-{n}")),
        ..GenerateOptions::new(n, 2)
    };
    generate(&o).map(|g| g.toml)
}
