//! The scenario file as written: TOML structs that mirror the file one to one.
//!
//! Nothing here is trusted. Every struct denies unknown fields so that a typo is an
//! error, not a silently ignored setting; `resolve.rs` turns these into the
//! validated types of `config::Swarm`.

use std::collections::BTreeMap;

use serde::Deserialize;

/// A matrix in TOML: a list of rows.
pub type RawMatrix = Vec<Vec<f64>>;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    /// Human-readable name of the case (defaults to the file stem).
    pub name: Option<String>,
    pub description: Option<String>,
    pub system: RawSystem,
    pub formation: RawFormation,
    pub trigger: RawTrigger,
    pub adaptive: RawAdaptive,
    pub simulation: RawSimulation,
    /// The true plant (default: the linear system itself).
    #[serde(default)]
    pub plant: Option<RawPlant>,
    #[serde(default)]
    pub initial: Option<RawInitial>,
    /// Named target transformations (Table 1 of the paper).
    #[serde(default, rename = "scenario")]
    pub scenarios: Vec<RawScenario>,
    /// Named sequences of scenarios: a maneuver switching the leader targets.
    #[serde(default, rename = "maneuver")]
    pub maneuvers: Vec<RawManeuver>,
    /// The channel model (`[network]`); perfect links when absent.
    pub network: Option<super::RawNetwork>,
    /// Restart policy of `run` (`[recovery]`).
    pub recovery: Option<super::RawRecovery>,
    /// Which host runs which agents under `run --hosts` (`[placement]`).
    pub placement: Option<super::RawPlacement>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSystem {
    #[serde(rename = "A")]
    pub a: RawMatrix,
    #[serde(rename = "B")]
    pub b: RawMatrix,
    /// Output matrix; when present only q = Cp is measured and the output-based
    /// scheme (Section III-B) runs.
    #[serde(rename = "C")]
    pub c: Option<RawMatrix>,
    /// Weight of the control Riccati equation (Theorem 1).
    #[serde(rename = "R1")]
    pub r1: RawMatrix,
    /// Weight of the observer Riccati equation (Theorem 3); required with `C`.
    #[serde(rename = "R2")]
    pub r2: Option<RawMatrix>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFormation {
    /// Nominal configuration a: one row per agent (agent ids are 1-based row numbers).
    pub nominal: RawMatrix,
    /// 1-based ids of the leaders.
    pub leaders: Vec<i64>,
    /// Undirected edges of the communication graph, 1-based `[i, j]` pairs.
    pub edges: Vec<Vec<i64>>,
    /// Optional explicit stress matrix Ω (n×n); computed when absent.
    pub stress: Option<RawMatrix>,
    /// Optional explicit stress as edge weights w_ij = −Ω_ij, one per entry of `edges`
    /// (same order); an alternative to `stress` for large swarms.
    pub stress_weights: Option<Vec<f64>>,
    /// How to design the stress when neither `stress` nor `stress_weights` is given:
    /// "sdp", "local", "conditioned" or "auto" (default; SDP up to 60 agents,
    /// conditioned above).
    pub stress_method: Option<String>,
    /// The factor Ω is scaled by: "auto" (the largest admissible for the Euler step at
    /// dt, `design::scale`; the default for a designed stress) or a positive number
    /// (1 is the default for an explicit stress, which is never rescaled unless asked).
    pub stress_scale: Option<RawScale>,
    /// 0-based state components that carry positions (default: those not identically
    /// zero in `nominal`).
    pub position_components: Option<Vec<i64>>,
}

/// `formation.stress_scale`: `"auto"` or a number.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum RawScale {
    Number(f64),
    Word(String),
}

/// `[trigger]`. Besides `rule`, `leader` and `follower` it holds the rules' own
/// parameters (`period`, `beta`, …): whichever parameters the rule registry
/// (`control::trigger`) declares, checked by name in `rule.rs` (an unknown key is an
/// error there, as `deny_unknown_fields` makes it elsewhere).
#[derive(Debug, Clone, Deserialize)]
pub struct RawTrigger {
    /// The triggering rule (`control::trigger`'s registry; default "adaptive").
    pub rule: Option<String>,
    pub leader: RawTriggerParams,
    pub follower: RawTriggerParams,
    /// Every other key: a rule parameter, by name.
    #[serde(flatten)]
    pub params: BTreeMap<String, toml::Value>,
}

/// μ and ϖ of the threshold term μ·e^(−ϖt) in (6.1)/(6.2) and (42.1)/(42.2).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTriggerParams {
    pub mu: f64,
    pub varpi: f64,
}

/// Initial values of the adaptive parameters (7.1)–(7.3) / (43.1)–(43.3) and (3).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAdaptive {
    /// γᵢ(0) > 0, leaders.
    pub gamma0: f64,
    /// φᵢ(0) > 0 (weight of ‖ε_p‖² in the follower trigger), followers.
    pub varphi0: f64,
    /// ϕᵢ(0) > 0 (weight of dᵢ‖ε_y‖²), followers.
    pub phi0: f64,
    /// dᵢ(0) > 1, followers.
    pub d0: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSimulation {
    /// Step size in seconds (forward Euler).
    pub dt: f64,
    /// Duration of one scenario in seconds.
    pub duration: f64,
}

/// `[plant]`: which true plant the agents' states follow (`control::plant`'s
/// registry). Besides `model` it holds the plant's own parameters (`min_speed`, …),
/// checked by name in `plant.rs`.
#[derive(Debug, Clone, Deserialize)]
pub struct RawPlant {
    /// "linear" (ṗ = Ap + Bu, the default), "unicycle" (56), … (the registry's names).
    pub model: String,
    /// Every other key: a plant parameter, by name.
    #[serde(flatten)]
    pub params: BTreeMap<String, toml::Value>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawInitial {
    /// Seed of the uniform random initial states (default 1).
    pub seed: Option<u64>,
    /// Range of each state component, `[low, high]` (default `[-5, 5]`).
    pub range: Option<Vec<f64>>,
    /// Explicit initial states p(0), one row per agent; overrides the random draw.
    pub states: Option<RawMatrix>,
    /// Explicit observer states z(0), one row per agent (default zero).
    pub observer: Option<RawMatrix>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScenario {
    pub name: String,
    pub description: Option<String>,
    /// Γ, d×d.
    #[serde(rename = "Gamma")]
    pub gamma: RawMatrix,
    /// b, length d.
    pub b: Vec<f64>,
    /// The paper's per-agent event counts for this row (Tables 2 and 3).
    pub paper_events: Option<Vec<i64>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawManeuver {
    pub name: String,
    /// Scenario names in order; each segment lasts `simulation.duration`.
    pub sequence: Vec<String>,
}
