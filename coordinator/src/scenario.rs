//! A scenario file made ready for one command: loaded and validated, the command
//! line's channel model and triggering rule applied, the selected plans resolved.
//!
//! Why this exists: `simulate`, `run` and `compare` (and the engine under `run`) all
//! start this way; one function keeps their order of checks and their error
//! messages the same.

use std::path::Path;

use anyhow::{Context, Result};
use design::config::{NetworkOverrides, Plan, Swarm};

/// Loads `config`, applies `network` (the `--loss`, `--delay`, … flags) and `rule`
/// (`--trigger`), and resolves `selector` (a scenario name, `all`, a maneuver or a
/// comma-separated chain) into its plans.
pub fn load(
    config: &Path,
    selector: &str,
    rule: Option<&str>,
    network: &NetworkOverrides,
) -> Result<(Swarm, Vec<Plan>)> {
    let mut swarm = Swarm::load(config)?;
    apply_network(&mut swarm, network)?;
    if let Some(rule) = rule {
        swarm.set_rule(rule)?;
    }
    let plans = swarm.plans(selector)?;
    Ok((swarm, plans))
}

/// Applies the command line's channel model to `swarm`; an out-of-range value is an
/// error naming it.
pub fn apply_network(swarm: &mut Swarm, network: &NetworkOverrides) -> Result<()> {
    if network.is_empty() {
        return Ok(());
    }
    swarm
        .network
        .override_with(network)
        .context("--loss/--delay/--jitter/--delay-ms/--jitter-ms")
}

/// The help line of `--trigger`, from the rule registry.
pub fn trigger_help() -> String {
    format!(
        "Triggering rule ({}), with the parameters of the file's [trigger] table; \
         default: the file's `trigger.rule`",
        control::trigger::names().join(", ")
    )
}

/// Prints the design's warnings (for the scenario's duration) to stderr, before a
/// run starts, so that a run that cannot form says so up front.
pub fn print_warnings(swarm: &Swarm) {
    for w in swarm.warnings(swarm.duration) {
        eprintln!("warning: {w}");
    }
}
