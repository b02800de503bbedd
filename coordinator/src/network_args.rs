//! The channel-model flags shared by `simulate` and `run`: they replace the
//! scenario's `[network]` defaults (its `[[network.link]]` overrides still apply).

use anyhow::{Context, Result};
use design::config::{NetworkOverrides, Swarm};

/// `--loss`, `--delay`, `--jitter`, `--delay-ms`, `--jitter-ms`, `--net-seed`.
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

    /// Applies the flags to `swarm`'s channel model; an out-of-range value is an error
    /// naming it.
    pub fn apply(&self, swarm: &mut Swarm) -> Result<()> {
        let o = self.overrides();
        if o.is_empty() {
            return Ok(());
        }
        swarm
            .network
            .override_with(&o)
            .context("--loss/--delay/--jitter/--delay-ms/--jitter-ms")
    }
}
