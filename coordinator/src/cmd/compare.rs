//! `coordinator compare`: the triggering rules against each other on the same
//! initial states (the comparison itself is `compare`).

use std::path::PathBuf;

use anyhow::Result;

use super::flags::ScenarioFlags;
use crate::compare::{compare, CompareMode, CompareOptions};

/// Arguments of `coordinator compare`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioFlags,
    #[arg(long, value_delimiter = ',', help = rules_help())]
    pub rules: Option<Vec<String>>,
    /// Number of seeds: the file's `initial.seed` and the N−1 after it.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..))]
    pub seeds: u64,
    #[arg(long, value_enum, default_value_t = CompareMode::Simulate)]
    pub mode: CompareMode,
    /// Output directory (default: out/<config name>/compare).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
}

/// The help line of `--rules`, from the rule registry.
fn rules_help() -> String {
    format!(
        "Comma-separated rules (default: every rule: {})",
        control::trigger::names().join(", ")
    )
}

pub fn run(args: Args) -> Result<()> {
    let options = CompareOptions {
        config: args.scenario.config.clone(),
        scenario: args.scenario.scenario.clone(),
        network: args.scenario.network.overrides(),
        rules: args.rules,
        seeds: args.seeds,
        mode: args.mode,
        out: args.out,
        quiet: args.quiet,
    };
    compare(&options).map(|_| ())
}
