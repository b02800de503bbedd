//! The triggering rules: when an agent broadcasts a new sample, behind one registry.
//!
//! Why this exists: the paper's claim is that its adaptive event-triggering saves
//! communication. Judging it needs the baselines on the same runs, behind one type
//! that every mode (in-process reference, lockstep, real time) steps the same way.
//! Each rule is one file implementing [`Rule`] (`rule.rs`), and the [`rules!`] list
//! below is the registry: it generates [`TriggerRule`] (one variant per rule), its
//! names, help texts and parameter lists, and the dispatch. **Adding a rule is one
//! file and one line in that list** (see ARCHITECTURE.md, "Add a rule").
//!
//! Every rule answers, at instant tₖ:
//! - [`Trigger::fires`]: does the agent broadcast at tₖ? `f` evaluates the paper's
//!   triggering function fᵢ(tₖ) ((6.1)/(6.2), (42.1)/(42.2)) with the samples
//!   broadcast before tₖ; rules that do not need it never call it;
//! - [`Trigger::adapts`]: do the adaptive laws (7.1)–(7.3)/(43.1)–(43.3) and ḋᵢ of
//!   (3) run? (`static` freezes them);
//! - and, after the Euler step, [`Trigger::after_step`] advances the rule's internal
//!   variable (the dynamic rule's ηᵢ).

mod rule;

pub use rule::{Param, Params, Rule, RuleError};
use wire::Spec;

/// What the registry knows of one rule, for help texts and error messages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RuleInfo {
    pub name: &'static str,
    pub help: &'static str,
    pub params: &'static [Param],
}

/// The registry: `Variant => module::Type` per rule, each module one file.
macro_rules! rules {
    ($($variant:ident => $module:ident :: $ty:ident),+ $(,)?) => {
        $(mod $module;)+
        $(pub use $module::$ty;)+

        /// The registered rules' files (for the test that finds unregistered ones).
        #[cfg(test)]
        const MODULES: &[&str] = &[$(stringify!($module)),+];

        /// A triggering rule with its own parameters: one variant per rule of the
        /// registry.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum TriggerRule {
            $($variant($ty),)+
        }

        /// Every rule, in registry order.
        pub const RULES: &[RuleInfo] = &[
            $(RuleInfo { name: <$ty as Rule>::NAME, help: <$ty as Rule>::HELP, params: <$ty as Rule>::PARAMS },)+
        ];

        impl TriggerRule {
            /// The rule's name (one of [`RULES`]).
            pub fn name(&self) -> &'static str {
                match self {
                    $(TriggerRule::$variant(_) => <$ty as Rule>::NAME,)+
                }
            }

            /// The rule called `name` with `params` (defaults for the others), checked.
            pub fn build(name: &str, params: &Params) -> Result<TriggerRule, RuleError> {
                $(if name == <$ty as Rule>::NAME {
                    return Ok(TriggerRule::$variant(<$ty as Rule>::from_params(params)?));
                })+
                Err(RuleError {
                    field: "trigger.rule".to_owned(),
                    message: format!("no rule named {name:?} (known: {})", names().join(", ")),
                })
            }

            /// Its parameter values.
            pub fn params(&self) -> Vec<(String, f64)> {
                match self {
                    $(TriggerRule::$variant(r) => r.params(),)+
                }
            }

            fn fires_at(&self, eta: f64, k: u64, f: impl FnOnce() -> f64) -> bool {
                match self {
                    $(TriggerRule::$variant(r) => r.fires(eta, k, f),)+
                }
            }

            fn adapts(&self) -> bool {
                match self {
                    $(TriggerRule::$variant(r) => r.adapts(),)+
                }
            }

            fn eta0(&self) -> Option<f64> {
                match self {
                    $(TriggerRule::$variant(r) => r.eta0(),)+
                }
            }

            fn next_eta(&self, eta: f64, dt: f64, f_after: f64) -> f64 {
                match self {
                    $(TriggerRule::$variant(r) => r.next_eta(eta, dt, f_after),)+
                }
            }
        }
    };
}

rules! {
    Adaptive => adaptive::Adaptive,
    Static => static_rule::Static,
    Dynamic => dynamic::Dynamic,
    Periodic => periodic::Periodic,
    PeriodicEvent => periodic_event::PeriodicEvent,
    Continuous => continuous::Continuous,
}

/// Every rule's name, in registry order.
pub fn names() -> Vec<&'static str> {
    RULES.iter().map(|r| r.name).collect()
}

/// Every parameter some rule reads, once each, in registry order.
pub fn all_params() -> Vec<Param> {
    let mut out: Vec<Param> = Vec::new();
    for p in RULES.iter().flat_map(|r| r.params) {
        if !out.iter().any(|q| q.name == p.name) {
            out.push(*p);
        }
    }
    out
}

/// "adaptive (…), static (…), …": the rules for `--help` and error messages.
pub fn help() -> String {
    RULES
        .iter()
        .map(|r| format!("{} ({})", r.name, r.help))
        .collect::<Vec<_>>()
        .join("; ")
}

impl TriggerRule {
    /// The rule a slice names, with its parameters.
    pub fn from_spec(spec: &Spec) -> Result<TriggerRule, RuleError> {
        TriggerRule::build(&spec.name, &Params::from(spec))
    }

    /// The rule as a slice carries it.
    pub fn spec(&self) -> Spec {
        Spec {
            name: self.name().to_owned(),
            params: self.params(),
        }
    }
}

/// One agent's rule at run time.
#[derive(Debug, Clone, PartialEq)]
pub struct Trigger {
    rule: TriggerRule,
    /// The internal variable (the dynamic rule's ηᵢ ≥ 0; 0 and unused for the others).
    eta: f64,
}

impl Trigger {
    pub fn new(rule: TriggerRule) -> Trigger {
        Trigger {
            eta: rule.eta0().unwrap_or(0.0),
            rule,
        }
    }

    pub fn rule(&self) -> &TriggerRule {
        &self.rule
    }

    /// The internal variable of a rule that has one (None for the others).
    pub fn eta(&self) -> Option<f64> {
        self.rule.eta0().map(|_| self.eta)
    }

    /// Whether the agent broadcasts at instant `k`; `f` is the paper's fᵢ(tₖ) with the
    /// samples broadcast before tₖ, evaluated only by the rules that need it.
    pub fn fires(&self, k: u64, f: impl FnOnce() -> f64) -> bool {
        self.rule.fires_at(self.eta, k, f)
    }

    /// Whether the adaptive laws run (all rules but `static`).
    pub fn adapts(&self) -> bool {
        self.rule.adapts()
    }

    /// Whether [`Trigger::after_step`] needs fᵢ (only rules with an internal variable).
    pub fn needs_after_step(&self) -> bool {
        self.rule.eta0().is_some()
    }

    /// After the Euler step of instant tₖ (length `dt`): `f_after` is fᵢ(tₖ) with the
    /// samples in force after tₖ's events, as every other law of the step uses them.
    pub fn after_step(&mut self, dt: f64, f_after: f64) {
        self.eta = self.rule.next_eta(self.eta, dt, f_after);
    }
}

#[cfg(test)]
mod tests;
