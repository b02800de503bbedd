//! What a triggering rule is to the registry: a name, a help text, the `[trigger]`
//! parameters it reads, and its decision at an instant.
//!
//! Why this exists: every rule file implements [`Rule`] and `mod.rs` lists the rules
//! once; names, help texts, parameter lists and error messages all come from here, so
//! a new rule is one file plus one line.

pub use crate::params::{Param, Params};

/// A rule parameter out of range: the field (`trigger.<name>`) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct RuleError {
    pub field: String,
    pub message: String,
}

impl RuleError {
    pub fn of(param: &str, message: impl Into<String>) -> RuleError {
        RuleError {
            field: format!("trigger.{param}"),
            message: message.into(),
        }
    }
}

/// The value of `param` (as given or its default), which a rule parameter always has.
pub fn value(params: &Params, param: &Param) -> f64 {
    params.get(param).unwrap_or(f64::NAN)
}

/// A positive whole number of instants (`period`).
pub fn instants(param: &Param, value: f64) -> Result<u32, RuleError> {
    if value.fract() != 0.0 || !(1.0..=f64::from(u32::MAX)).contains(&value) {
        return Err(RuleError::of(
            param.name,
            format!("must be ≥ 1 (instants), found {value}"),
        ));
    }
    Ok(value as u32)
}

/// One triggering rule (see `mod.rs` for the registry and the step semantics).
pub trait Rule: Sized + Copy + PartialEq + std::fmt::Debug {
    /// The name in the scenario file and on the command line.
    const NAME: &'static str;
    /// One line for `--help` and the README.
    const HELP: &'static str;
    /// The `[trigger]` parameters it reads.
    const PARAMS: &'static [Param];

    /// The rule with the values of `params` (defaults for those not given), checked.
    fn from_params(params: &Params) -> Result<Self, RuleError>;

    /// Its parameter values, as a slice's spec carries them.
    fn params(&self) -> Vec<(String, f64)>;

    /// Whether the agent broadcasts at instant `k`; `eta` is the rule's internal
    /// variable, `f` the paper's fᵢ(tₖ) with the samples broadcast before tₖ,
    /// evaluated only by rules that need it.
    fn fires(&self, eta: f64, k: u64, f: impl FnOnce() -> f64) -> bool;

    /// Whether the adaptive laws run (all rules but `static`).
    fn adapts(&self) -> bool {
        true
    }

    /// The internal variable's initial value, for rules that have one.
    fn eta0(&self) -> Option<f64> {
        None
    }

    /// The internal variable after the Euler step of length `dt`, from fᵢ with the
    /// samples in force after tₖ's events (rules with an internal variable only).
    fn next_eta(&self, eta: f64, _dt: f64, _f_after: f64) -> f64 {
        eta
    }
}
