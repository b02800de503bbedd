//! What to generate: the options of `coordinator generate`, field for field, and their
//! defaults (how many leaders, where).
//!
//! Why apart from `mod.rs`: the writer and the checks read the options, and
//! `generate` calls them; this leaf keeps the imports one way.

use super::dynamics::Plant;
use super::graph::GraphRule;
use super::layout::LeaderPlacement;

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
