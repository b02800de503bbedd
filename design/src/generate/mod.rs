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

pub mod dynamics;
mod error;
pub mod graph;
pub mod layout;
mod options;
mod summary;
mod write;

#[cfg(test)]
mod tests;

use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::stress::{check_leaders_span, design_stress, stacked_formation};

pub use dynamics::Plant;
pub use error::GenerateError;
pub use graph::GraphRule;
pub use layout::LeaderPlacement;
pub use options::{
    default_leaders, default_placement, GenerateOptions, StressOutput, MAX_AGENTS, MAX_DENSE_AGENTS,
};
pub use summary::{Generated, Summary};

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
    let (positions, edges) = stacked_formation(o.agents, o.dim, o.seed);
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
