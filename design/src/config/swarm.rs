//! The validated swarm and its parts: what the control core, the runtime and the
//! reports read of a scenario once it has passed validation.
//!
//! Why apart from `mod.rs`: every step of validation builds these types, and the
//! swarm's own methods (plans, rule switching, reseeding) use none of them; a leaf
//! keeps the imports one way.

use control::plant::PlantModel;
use control::trigger::{Params, TriggerRule};
use nalgebra::{DMatrix, DVector};
use wire::{AdaptiveInit, Role, Scheme, TriggerParams};

use super::network::Network;
use super::placement::Placement;
use super::recovery::Recovery;
use super::ConfigError;
use crate::compensation::Compensation;
use crate::scale::ScaleAnalysis;
use crate::stress::StressDesign;

/// The linear system (1) and its design.
#[derive(Debug, Clone)]
pub struct System {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: Option<DMatrix<f64>>,
    pub r1: DMatrix<f64>,
    pub r2: Option<DMatrix<f64>>,
    /// Solution of PA + AᵀP − PBBᵀP + R₁ = 0 (Theorem 1).
    pub p_care: DMatrix<f64>,
    /// K = −BᵀP.
    pub k_gain: DMatrix<f64>,
    /// Solution of QAᵀ + AQ − QCᵀCQ + R₂ = 0 (Theorem 3), output-based only.
    pub q_care: Option<DMatrix<f64>>,
    /// F = −QCᵀ, output-based only.
    pub f_gain: Option<DMatrix<f64>>,
    /// Remark 3: vᵢ from p*ᵢ.
    pub compensation: Compensation,
}

impl System {
    /// State dimension d.
    pub fn dim(&self) -> usize {
        self.a.nrows()
    }
    /// Input dimension m (also the dimension of vᵢ and yᵢ).
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }
}

/// Initial condition of one agent.
#[derive(Debug, Clone, PartialEq)]
pub struct InitialState {
    /// p(0).
    pub p: DVector<f64>,
    /// z(0), the observer state (output-based scheme; zero unless configured).
    pub z: DVector<f64>,
}

/// One target transformation (a row of Table 1).
#[derive(Debug, Clone)]
pub struct Scenario {
    pub name: String,
    pub description: Option<String>,
    pub gamma: DMatrix<f64>,
    pub b: DVector<f64>,
    /// Γaᵢ + b for every agent (the leaders' p*ᵢ; the followers' true affine target).
    pub targets: Vec<DVector<f64>>,
    /// The paper's event count per agent (Tables 2 and 3), if known.
    pub paper_events: Option<Vec<u32>>,
}

/// A stretch of a run during which one scenario's targets hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Segment {
    /// Index into `Swarm::scenarios`.
    pub scenario: usize,
    /// First instant k of the segment.
    pub start_step: usize,
}

/// What one run executes: one scenario, or a chain of them (a maneuver).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Plan {
    pub name: String,
    pub segments: Vec<Segment>,
    /// Total number of instants N.
    pub steps: usize,
}

impl Plan {
    /// The segment in force at instant k.
    pub fn segment_at(&self, k: usize) -> &Segment {
        let idx = self
            .segments
            .iter()
            .rposition(|s| s.start_step <= k)
            .unwrap_or(0);
        &self.segments[idx]
    }
    /// The segment that starts exactly at instant k, if any (k > 0 is a target switch).
    pub fn switch_at(&self, k: usize) -> Option<&Segment> {
        self.segments.iter().find(|s| s.start_step == k)
    }
    /// The scenario whose targets hold at the end of the run.
    pub fn final_scenario(&self) -> usize {
        self.segments.last().map(|s| s.scenario).unwrap_or(0)
    }
}

/// The seeded uniform draw of the initial states p(0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialDraw {
    pub seed: u64,
    pub range: (f64, f64),
}

/// A named sequence of scenarios.
#[derive(Debug, Clone)]
pub struct Maneuver {
    pub name: String,
    pub sequence: Vec<usize>,
}

/// A validated swarm: everything the control core and the runtime need.
#[derive(Debug, Clone)]
pub struct Swarm {
    pub name: String,
    pub description: Option<String>,
    pub scheme: Scheme,
    pub system: System,
    /// Number of agents n.
    pub n: usize,
    pub roles: Vec<Role>,
    /// Nominal configuration, n×d (row i is aᵢ).
    pub nominal: DMatrix<f64>,
    /// 0-based state components that carry positions (the stress is computed on these).
    pub position_components: Vec<usize>,
    /// 0-based undirected edges as given in the file.
    pub edges: Vec<(usize, usize)>,
    /// Ω in force: the design (or the file's stress) times `stress_scale.scale`.
    pub stress: StressDesign,
    /// The scale of Ω and the admissible range for the Euler step (`design::scale`).
    pub stress_scale: ScaleAnalysis,
    /// Neighbours of each agent in ascending index, with wᵢⱼ = −Ωᵢⱼ.
    pub neighbours: Vec<Vec<control::law::Neighbour>>,
    pub trigger_leader: TriggerParams,
    pub trigger_follower: TriggerParams,
    /// The triggering rule every agent runs (`[trigger] rule`, default `adaptive`).
    pub trigger_rule: TriggerRule,
    /// The `[trigger]` table's rule parameters, to switch rules by name (defaults come
    /// from each rule's registry entry).
    pub trigger_params: Params,
    pub adaptive: AdaptiveInit,
    /// The true plant of every agent (`[plant]`; linear by default).
    pub plant: PlantModel,
    pub dt: f64,
    pub duration: f64,
    /// Instants per scenario: N = duration / dt.
    pub steps: usize,
    pub initial: Vec<InitialState>,
    /// How `initial` was drawn: seed and range, or None for explicit `initial.states`.
    pub initial_draw: Option<InitialDraw>,
    pub scenarios: Vec<Scenario>,
    pub maneuvers: Vec<Maneuver>,
    /// The channel model on every link (`[network]`; perfect when absent).
    pub network: Network,
    /// What `run` does when an agent dies mid-run (`[recovery]`).
    pub recovery: Recovery,
    /// Which host runs which agents under `run --hosts` (`[placement]`).
    pub placement: Placement,
}

impl Swarm {
    /// Selects the triggering rule called `name`, with the parameters of the file's
    /// `[trigger]` table (`--trigger NAME`).
    pub fn set_rule(&mut self, name: &str) -> Result<(), ConfigError> {
        let rule = TriggerRule::build(name.trim(), &self.trigger_params).map_err(|e| {
            ConfigError::Invalid {
                field: "--trigger".to_owned(),
                message: if e.field == "trigger.rule" {
                    e.message
                } else {
                    e.to_string()
                },
            }
        })?;
        self.trigger_rule = rule;
        Ok(())
    }

    /// Redraws the initial states p(0) with `seed` (same range and order as the
    /// file's draw; z(0) unchanged). Fails for explicit `initial.states`.
    pub fn reseed(&mut self, seed: u64) -> Result<(), ConfigError> {
        let draw = self.initial_draw.ok_or_else(|| ConfigError::Invalid {
            field: "initial.states".to_owned(),
            message: "explicit initial states cannot be redrawn with another seed".to_owned(),
        })?;
        let p = super::draw::draw_states(self.n, self.system.dim(), seed, draw.range);
        for (i, s) in self.initial.iter_mut().enumerate() {
            s.p = p.row(i).transpose();
        }
        self.initial_draw = Some(InitialDraw { seed, ..draw });
        Ok(())
    }

    pub fn role(&self, i: usize) -> Role {
        self.roles[i]
    }

    pub fn leaders(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.n).filter(|&i| self.roles[i] == Role::Leader)
    }

    pub fn followers(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.n).filter(|&i| self.roles[i] == Role::Follower)
    }

    pub fn scenario_index(&self, name: &str) -> Option<usize> {
        self.scenarios.iter().position(|s| s.name == name)
    }

    /// Turns a `--scenario` selector into run plans:
    /// `all` runs every scenario on its own; a maneuver name or a comma-separated
    /// list (`nominal,rotation,scale-up`) runs one chained plan, each segment lasting
    /// `simulation.duration`; a single name runs that scenario.
    pub fn plans(&self, selector: &str) -> Result<Vec<Plan>, ConfigError> {
        let selector = selector.trim();
        if selector == "all" {
            return Ok((0..self.scenarios.len())
                .map(|i| self.chain_plan(self.scenarios[i].name.clone(), &[i]))
                .collect());
        }
        if let Some(m) = self.maneuvers.iter().find(|m| m.name == selector) {
            return Ok(vec![self.chain_plan(m.name.clone(), &m.sequence)]);
        }
        let mut seq = Vec::new();
        for name in selector.split(',').map(str::trim) {
            let idx = self
                .scenario_index(name)
                .ok_or_else(|| ConfigError::Invalid {
                    field: "--scenario".to_owned(),
                    message: format!(
                        "no scenario or maneuver named {name:?} (known: {})",
                        self.known_names().join(", ")
                    ),
                })?;
            seq.push(idx);
        }
        let name = seq
            .iter()
            .map(|&i| self.scenarios[i].name.as_str())
            .collect::<Vec<_>>()
            .join("+");
        Ok(vec![self.chain_plan(name, &seq)])
    }

    /// The same swarm on another plant (the controller and design unchanged): the
    /// linear model a unicycle run is compared with.
    pub fn with_plant(&self, plant: PlantModel) -> Swarm {
        Swarm {
            plant,
            ..self.clone()
        }
    }

    fn known_names(&self) -> Vec<String> {
        let mut names = vec!["all".to_owned()];
        names.extend(self.scenarios.iter().map(|s| s.name.clone()));
        names.extend(self.maneuvers.iter().map(|m| m.name.clone()));
        names
    }

    fn chain_plan(&self, name: String, sequence: &[usize]) -> Plan {
        let segments = sequence
            .iter()
            .enumerate()
            .map(|(j, &scenario)| Segment {
                scenario,
                start_step: j * self.steps,
            })
            .collect();
        Plan {
            name,
            segments,
            steps: self.steps * sequence.len(),
        }
    }
}
