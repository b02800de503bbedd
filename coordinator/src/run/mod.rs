//! `coordinator run`: the swarm over Zenoh (placeholder until the runtime lands).

/// Arguments of `coordinator run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {}

pub async fn run_command(_args: RunArgs) -> anyhow::Result<()> {
    anyhow::bail!("not yet")
}
