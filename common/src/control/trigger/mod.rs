//! The triggering rules: when an agent broadcasts a new sample.
//!
//! Why this exists: the paper's claim is that its adaptive event-triggering saves
//! communication. Judging it needs the baselines on the same runs, behind one type
//! that every mode (in-process reference, lockstep, real time) steps the same way.
//! [`TriggerRule`] is what a scenario selects and what travels in an agent's slice;
//! [`Trigger`] is one agent's rule at run time (with its internal variable, if the
//! rule has one). Each rule lives in its own file; adding one is a new file, one
//! variant here and its arms in the three `match`es below.
//!
//! Every rule answers the same two questions at instant tₖ:
//! - [`Trigger::fires`]: does the agent broadcast at tₖ? `f` evaluates the paper's
//!   triggering function fᵢ(tₖ) ((6.1)/(6.2), (42.1)/(42.2)) with the samples broadcast
//!   before tₖ; rules that do not need it never call it;
//! - [`Trigger::adapts`]: do the adaptive laws (7.1)–(7.3)/(43.1)–(43.3) and ḋᵢ of (3)
//!   run? (`static` freezes them);
//! - and, after the Euler step, [`Trigger::after_step`] advances the rule's internal
//!   variable (the dynamic rule's ηᵢ).

mod adaptive;
mod continuous;
mod dynamic;
mod periodic;
mod periodic_event;
mod static_rule;

use serde::{Deserialize, Serialize};

pub use dynamic::DynamicParams;

/// A triggering rule and its own parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum TriggerRule {
    /// The paper's rules (6.x)/(42.x) with the adaptive laws (7.x)/(43.x): the default.
    Adaptive,
    /// The same functions, adaptive parameters frozen at their initial values.
    Static,
    /// Girard's (2015) dynamic event-trigger on the slack of the paper's function.
    Dynamic(DynamicParams),
    /// Time-triggered: a broadcast every `period` instants.
    Periodic { period: u32 },
    /// The paper's condition checked only every `period` instants (Heemels 2013).
    PeriodicEvent { period: u32 },
    /// A broadcast at every instant.
    Continuous,
}

/// Every rule's name, as in the scenario file and on the command line.
pub const RULE_NAMES: [&str; 6] = [
    "adaptive",
    "static",
    "dynamic",
    "periodic",
    "periodic-event",
    "continuous",
];

/// A rule parameter out of range: the field (within `[trigger]`) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct RuleError {
    pub field: &'static str,
    pub message: String,
}

impl TriggerRule {
    /// The rule's name (one of [`RULE_NAMES`]).
    pub fn name(&self) -> &'static str {
        match self {
            TriggerRule::Adaptive => "adaptive",
            TriggerRule::Static => "static",
            TriggerRule::Dynamic(_) => "dynamic",
            TriggerRule::Periodic { .. } => "periodic",
            TriggerRule::PeriodicEvent { .. } => "periodic-event",
            TriggerRule::Continuous => "continuous",
        }
    }

    /// Rejects parameters out of range (a received slice is checked with this too).
    pub fn check(&self) -> Result<(), RuleError> {
        match self {
            TriggerRule::Dynamic(p) => p.check(),
            TriggerRule::Periodic { period } | TriggerRule::PeriodicEvent { period } => {
                periodic::check(*period)
            }
            TriggerRule::Adaptive | TriggerRule::Static | TriggerRule::Continuous => Ok(()),
        }
    }
}

/// One agent's rule at run time.
#[derive(Debug, Clone, PartialEq)]
pub struct Trigger {
    rule: TriggerRule,
    /// The dynamic rule's internal variable ηᵢ ≥ 0 (0 and unused for the others).
    eta: f64,
}

impl Trigger {
    pub fn new(rule: TriggerRule) -> Trigger {
        let eta = match &rule {
            TriggerRule::Dynamic(p) => p.eta0,
            _ => 0.0,
        };
        Trigger { rule, eta }
    }

    pub fn rule(&self) -> &TriggerRule {
        &self.rule
    }

    /// The dynamic rule's ηᵢ (None for the other rules).
    pub fn eta(&self) -> Option<f64> {
        matches!(self.rule, TriggerRule::Dynamic(_)).then_some(self.eta)
    }

    /// Whether the agent broadcasts at instant `k`; `f` is the paper's fᵢ(tₖ) with the
    /// samples broadcast before tₖ, evaluated only by the rules that need it.
    pub fn fires(&self, k: u64, f: impl FnOnce() -> f64) -> bool {
        match &self.rule {
            TriggerRule::Adaptive => adaptive::fires(f()),
            TriggerRule::Static => static_rule::fires(f()),
            TriggerRule::Dynamic(p) => p.fires(self.eta, f()),
            TriggerRule::Periodic { period } => periodic::fires(*period, k),
            TriggerRule::PeriodicEvent { period } => periodic_event::fires(*period, k, f),
            TriggerRule::Continuous => continuous::fires(k),
        }
    }

    /// Whether the adaptive laws run (all rules but `static`).
    pub fn adapts(&self) -> bool {
        !matches!(self.rule, TriggerRule::Static)
    }

    /// Whether [`Trigger::after_step`] needs fᵢ (only rules with an internal variable).
    pub fn needs_after_step(&self) -> bool {
        matches!(self.rule, TriggerRule::Dynamic(_))
    }

    /// After the Euler step of instant tₖ (length `dt`): `f_after` is fᵢ(tₖ) with the
    /// samples in force after tₖ's events, as every other law of the step uses them.
    pub fn after_step(&mut self, dt: f64, f_after: f64) {
        if let TriggerRule::Dynamic(p) = &self.rule {
            self.eta = p.next_eta(self.eta, dt, f_after);
        }
    }
}

/// The parameters every rule can be built from by name: the scenario's `[trigger]`
/// table (with defaults), so that `--trigger NAME` and `coordinator compare` can
/// switch rules without another file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RuleOptions {
    /// `periodic`, `periodic-event`: instants between samplings (≥ 1).
    pub period: u32,
    /// `dynamic`: β, θ, η(0).
    pub dynamic: DynamicParams,
}

impl Default for RuleOptions {
    /// period 10 (0.1 s at dt = 0.01 s), β = 1, θ = 1, η(0) = 0: chosen before any
    /// run, not tuned.
    fn default() -> Self {
        RuleOptions {
            period: 10,
            dynamic: DynamicParams {
                beta: 1.0,
                theta: 1.0,
                eta0: 0.0,
            },
        }
    }
}

impl RuleOptions {
    /// The rule called `name` with these parameters; None for an unknown name.
    pub fn rule(&self, name: &str) -> Option<TriggerRule> {
        Some(match name {
            "adaptive" => TriggerRule::Adaptive,
            "static" => TriggerRule::Static,
            "dynamic" => TriggerRule::Dynamic(self.dynamic),
            "periodic" => TriggerRule::Periodic {
                period: self.period,
            },
            "periodic-event" => TriggerRule::PeriodicEvent {
                period: self.period,
            },
            "continuous" => TriggerRule::Continuous,
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests;
