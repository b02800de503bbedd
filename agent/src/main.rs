//! `agent`: one agent process of an affine-swarm run (normally started by
//! `coordinator run`; see the `agent` library for what it does).

use std::process::ExitCode;

use clap::Parser;

#[derive(Debug, Parser)]
#[command(
    name = "agent",
    version,
    about = "One agent of an affine-swarm run, over Zenoh"
)]
struct Cli {
    #[command(flatten)]
    args: agent::AgentArgs,
}

fn main() -> ExitCode {
    agent::main_with(Cli::parse().args)
}
