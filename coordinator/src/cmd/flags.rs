//! The flag groups several commands share: which scenario (`ScenarioFlags`: the
//! file, the selector, the channel model) and `--tolerance`.
//!
//! Why this exists: `simulate`, `run` and `compare` take a scenario the same way;
//! declaring the flags once keeps their names, defaults and help texts the same.

use std::path::PathBuf;

use anyhow::Result;
use design::config::{NetworkOverrides, Plan, Swarm};

/// The scenario of a command: the file, which of its scenarios, the channel model.
#[derive(Debug, Clone, clap::Args)]
pub struct ScenarioFlags {
    /// Scenario file (TOML), e.g. configs/case1-state.toml.
    pub config: PathBuf,
    /// Which scenario: a name, `all`, a maneuver name, or a comma-separated chain
    /// [default: all; compare: the file's first scenario].
    #[arg(long)]
    pub scenario: Option<String>,
    #[command(flatten)]
    pub network: NetworkArgs,
}

impl ScenarioFlags {
    /// The selector, `all` when not given.
    pub fn selector(&self) -> String {
        self.scenario.clone().unwrap_or_else(|| "all".to_owned())
    }

    /// Loads the file with the channel-model flags and `rule` applied, and resolves
    /// the selector.
    pub fn load(&self, rule: Option<&str>) -> Result<(Swarm, Vec<Plan>)> {
        crate::scenario::load(
            &self.config,
            &self.selector(),
            rule,
            &self.network.overrides(),
        )
    }
}

/// `--loss`, `--delay`, `--jitter`, `--delay-ms`, `--jitter-ms`, `--net-seed`: they
/// replace the scenario's `[network]` defaults (its `[[network.link]]` overrides
/// still apply).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct NetworkArgs {
    /// Probability in [0, 1] that a sample is lost on a link (replaces network.loss).
    #[arg(long, value_name = "P")]
    pub loss: Option<f64>,
    /// Delay of every sample, in instants (simulate and lockstep; network.delay).
    #[arg(long, value_name = "INSTANTS")]
    pub delay: Option<u32>,
    /// Extra delay drawn per sample uniformly from 0..=N instants (network.jitter).
    #[arg(long, value_name = "INSTANTS")]
    pub jitter: Option<u32>,
    /// Delay of every sample in real time, ms (network.delay_ms).
    #[arg(long, value_name = "MS")]
    pub delay_ms: Option<f64>,
    /// Extra real-time delay drawn per sample uniformly from [0, MS) (network.jitter_ms).
    #[arg(long, value_name = "MS")]
    pub jitter_ms: Option<f64>,
    /// Seed of the channel model's fates (network.seed).
    #[arg(long, value_name = "SEED")]
    pub net_seed: Option<u64>,
}

impl NetworkArgs {
    pub fn overrides(&self) -> NetworkOverrides {
        NetworkOverrides {
            seed: self.net_seed,
            loss: self.loss,
            delay: self.delay,
            jitter: self.jitter,
            delay_ms: self.delay_ms,
            jitter_ms: self.jitter_ms,
        }
    }
}

/// Parses `--tolerance`: a number in (0, 1].
pub fn tolerance(s: &str) -> Result<f64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if x.is_finite() && x > 0.0 && x <= 1.0 {
        Ok(x)
    } else {
        Err(format!(
            "{s} is not in (0, 1] (a fraction of the formation's diameter)"
        ))
    }
}
