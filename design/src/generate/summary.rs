//! What `generate` returns: the scenario file's text and the numbers of its one-line
//! report.

use std::fmt;

use nalgebra::DMatrix;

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
