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
mod cholesky;
mod cliques;
mod conditioned;
mod error;
mod evaluate;
mod global;
mod halves;
mod lanczos;
mod local;
mod ordering;
mod problem;
mod result;
mod schur;
mod sdp;
mod sparse;
mod stacked;
mod symsparse;

use nalgebra::DMatrix;

pub use check::{check_stress, check_stress_weights};
pub use conditioned::design_stress_conditioned;
pub use error::{EdgeFault, LeaderFault, StressError};
pub use global::design_stress;
pub use local::design_stress_local;
pub use problem::check_leaders_span;
pub use result::{Conditioning, StressDesign, DENSE_MAX_AGENTS, SDP_MAX_AGENTS, SPECTRUM_FEW};
pub use stacked::stacked_formation;

/// What the registry knows of one method, for help texts and error messages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodInfo {
    pub name: &'static str,
    pub help: &'static str,
}

/// The registry of stress methods: `Variant => module` per method, each module one
/// file with its `NAME`, `HELP` and `design(positions, edges, leaders)`. **Adding a
/// method is one file and one line here.** `auto` is not a method: it picks `sdp`
/// for n ≤ [`SDP_MAX_AGENTS`] and `conditioned` above.
macro_rules! methods {
    ($($variant:ident => $module:ident),+ $(,)?) => {
        /// How to design a stress when none is given explicitly.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
        pub enum StressMethod {
            $($variant,)+
            /// `sdp` up to [`SDP_MAX_AGENTS`] agents, `conditioned` above.
            #[default]
            Auto,
        }

        /// Every method, in registry order (`auto` last).
        pub const METHODS: &[MethodInfo] = &[
            $(MethodInfo { name: $module::NAME, help: $module::HELP },)+
            MethodInfo { name: "auto", help: "sdp up to 60 agents, conditioned above (the default)" },
        ];

        impl StressMethod {
            /// The method's name (`auto` for [`StressMethod::Auto`]).
            pub fn name(self) -> &'static str {
                match self {
                    $(StressMethod::$variant => $module::NAME,)+
                    StressMethod::Auto => "auto",
                }
            }

            /// The method called `name`.
            pub fn named(name: &str) -> Option<StressMethod> {
                $(if name == $module::NAME {
                    return Some(StressMethod::$variant);
                })+
                (name == "auto").then_some(StressMethod::Auto)
            }

            fn design(
                self,
                positions: &DMatrix<f64>,
                edges: &[(usize, usize)],
                leaders: &[usize],
            ) -> Result<StressDesign, StressError> {
                match self {
                    $(StressMethod::$variant => $module::design(positions, edges, leaders),)+
                    StressMethod::Auto => self.for_agents(positions.nrows()).design(positions, edges, leaders),
                }
            }
        }
    };
}

methods! {
    Sdp => global,
    Local => local,
    Conditioned => conditioned,
}

/// Every method's name, as in `formation.stress_method`.
pub fn method_names() -> Vec<&'static str> {
    METHODS.iter().map(|m| m.name).collect()
}

impl StressMethod {
    /// The concrete method for n agents (`Auto` resolved; never returns `Auto`).
    pub fn for_agents(self, n: usize) -> StressMethod {
        match self {
            StressMethod::Auto if n <= SDP_MAX_AGENTS => StressMethod::Sdp,
            StressMethod::Auto => StressMethod::Conditioned,
            other => other,
        }
    }
}

/// Design a stress with the given method (`Auto`: by the number of agents).
pub fn design_stress_with(
    method: StressMethod,
    positions: &DMatrix<f64>,
    edges: &[(usize, usize)],
    leaders: &[usize],
) -> Result<StressDesign, StressError> {
    method.design(positions, edges, leaders)
}

#[cfg(test)]
mod tests;
