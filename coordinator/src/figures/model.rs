//! What the figures draw, as plain numbers: agents, time series, positions, counts.
//! `extract` builds these from a run; the renderers depend on nothing else, so
//! every figure can be drawn from any data, however odd (empty, NaN, infinite).

/// One agent as the figures label it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AgentKey {
    /// 1-based id, as in the paper.
    pub id: usize,
    pub leader: bool,
}

impl AgentKey {
    /// `leader` / `follower`.
    pub fn role(&self) -> &'static str {
        if self.leader {
            "leader"
        } else {
            "follower"
        }
    }

    /// `agent 3 (leader)`.
    pub fn label(&self) -> String {
        format!("agent {} ({})", self.id, self.role())
    }

    /// `3 leader`, for legends.
    pub fn compact(&self) -> String {
        format!("{} {}", self.id, self.role())
    }
}

/// What every figure of a scenario shares.
#[derive(Debug, Clone, PartialEq)]
pub struct Meta {
    /// `case1-state · nominal`.
    pub title: String,
    pub agents: Vec<AgentKey>,
    /// Duration of the run in seconds (the time axes span [0, duration]).
    pub duration: f64,
    /// Instants (s) at which a maneuver switched the targets.
    pub switches: Vec<f64>,
}

/// One agent's curve: `(t, value)` pairs; non-finite values break the line.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Index into `Meta::agents`.
    pub agent: usize,
    pub points: Vec<(f64, f64)>,
}

/// One panel of a time-series figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub title: String,
    pub y_label: String,
    /// Log-scale y axis (values clamped to `style::LOG_FLOOR`).
    pub log: bool,
    pub curves: Vec<Curve>,
}

/// Positions of the agents over a run, in the position components only.
#[derive(Debug, Clone, PartialEq)]
pub struct Positions {
    /// Axis names with units, one per position component (`x (m)`).
    pub axes: Vec<String>,
    /// Per agent, per recorded instant, the position components.
    pub paths: Vec<Vec<Vec<f64>>>,
    /// Per agent, the nominal configuration aᵢ.
    pub nominal: Vec<Vec<f64>>,
    /// Per agent, the target Γaᵢ + b of the final scenario.
    pub target: Vec<Vec<f64>>,
    /// Undirected edges of the graph, 0-based agent indices.
    pub edges: Vec<(usize, usize)>,
    /// Name of the final scenario.
    pub target_name: String,
    /// Unicycle plant: per agent, per recorded instant (as `paths`), the heading θ
    /// in the x–y plane; empty otherwise.
    pub headings: Vec<Vec<f64>>,
}

/// Triggering instants of every agent.
#[derive(Debug, Clone, PartialEq)]
pub struct Events {
    /// Per agent (as `Meta::agents`), the event times in seconds.
    pub times: Vec<Vec<f64>>,
}

/// Events per agent, this run beside the paper's.
#[derive(Debug, Clone, PartialEq)]
pub struct Counts {
    /// Per agent (as `Meta::agents`).
    pub run: Vec<u64>,
    /// The paper's count per agent, when the paper has one for this scenario.
    pub paper: Option<Vec<Option<u32>>>,
    /// Where the paper's counts come from (`paper (Table 2)`).
    pub paper_label: String,
    /// Instants of the run (for the rate axis); 0 when unknown.
    pub steps: usize,
}
