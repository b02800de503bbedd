//! `coordinator`: command-line entry point. Parses the arguments and dispatches to
//! the subcommand's `run` (`coordinator::cmd`); all logic lives in the library.

use std::process::ExitCode;

use clap::Parser;
use coordinator::cmd::Command;

#[derive(Debug, Parser)]
#[command(
    name = "coordinator",
    version,
    about = "Affine formation control of a multi-agent swarm with adaptive event-triggering",
    long_about = "Affine formation control of a multi-agent swarm with adaptive event-triggering \
(Liu, Liu, Shu, Lam). `simulate` runs every agent in this process on the control core; \
`run` spawns one OS process per agent, talking over Zenoh only at events; `design` prints \
the gains, the stress matrix and the assumptions; `monitor` watches a running swarm; \
`generate` writes a scenario file for a large generated formation; `compare` runs the \
triggering rules against each other; `host` carries agents onto another machine; `replay` \
serves the live view (`--web`) of a finished run."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

fn main() -> ExitCode {
    match Cli::parse().command {
        Command::Agent(args) => agent::main_with(*args),
        command => {
            agent::init_tracing();
            match command.run() {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::FAILURE
                }
            }
        }
    }
}
