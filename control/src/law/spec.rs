//! What an agent is made of and what it broadcasts: its constant part (matrices,
//! gains, neighbours, trigger parameters) and its sample.
//!
//! Why apart from `agent.rs`: the leader's and follower's laws (`leader.rs`,
//! `follower.rs`) and the observer kernel need these, and the agent that owns them
//! needs those laws: this leaf keeps the imports pointing one way.

use nalgebra::DVector;
use wire::{Role, Scheme, TriggerParams};

/// One neighbour j of agent i, with the edge weight wᵢⱼ = −Ωᵢⱼ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbour {
    /// 0-based index of the neighbour.
    pub index: usize,
    pub weight: f64,
    pub role: Role,
}

/// What an agent broadcasts at its events.
///
/// `state` is p̂ᵢ (state-based) or ẑᵢ (output-based), length d; `comp` is the
/// leader's compensation vᵢ or the follower's estimate ŷᵢ, length m.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub state: DVector<f64>,
    pub comp: DVector<f64>,
}

/// The constant part of an agent: its matrices, gains and neighbours.
#[derive(Debug, Clone)]
pub struct AgentSpec {
    /// 0-based index (the paper's id minus one).
    pub index: usize,
    pub role: Role,
    pub scheme: Scheme,
    pub neighbours: Vec<Neighbour>,
    pub trigger: TriggerParams,
    pub a: nalgebra::DMatrix<f64>,
    pub b: nalgebra::DMatrix<f64>,
    pub k_gain: nalgebra::DMatrix<f64>,
    /// C and F of the observer (output-based scheme only).
    pub c: Option<nalgebra::DMatrix<f64>>,
    pub f_gain: Option<nalgebra::DMatrix<f64>>,
}

impl AgentSpec {
    pub fn dim(&self) -> usize {
        self.a.nrows()
    }
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }
}

/// ‖x − y‖² summed in index order.
pub(crate) fn dist2(x: &DVector<f64>, y: &DVector<f64>) -> f64 {
    let mut s = 0.0;
    for i in 0..x.len() {
        let e = x[i] - y[i];
        s += e * e;
    }
    s
}
