//! `coordinator`: command-line entry point. Parses arguments, sets up tracing and
//! calls the library; all logic lives in `coordinator::*`.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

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

#[derive(Debug, Subcommand)]
enum Command {
    /// Run every agent in this process (the reference run) and write the results.
    Simulate(coordinator::simulate::SimulateArgs),
    /// Print P, K (Q, F), Ω and its eigenvalues, the compensation terms and the assumptions.
    Design(coordinator::design_cmd::DesignArgs),
    /// Spawn one agent process per agent and run the swarm over Zenoh.
    #[command(after_help = RUN_TLS)]
    Run(Box<coordinator::engine::RunArgs>),
    /// Run the triggering rules on the same initial states and compare events and errors.
    Compare(coordinator::compare::CompareArgs),
    /// Attach to a running swarm and show each agent's events, rate, last sample, liveness.
    #[command(after_help = CLIENT_TLS)]
    Monitor(coordinator::monitor::MonitorArgs),
    /// Write a scenario file for a large generated formation (e.g. 1000 agents).
    Generate(coordinator::generate_cmd::GenerateArgs),
    /// Run a host daemon: a router on this machine joined to the coordinator's, which
    /// starts the agents `run --hosts` places here.
    #[command(after_help = HOST_TLS)]
    Host(coordinator::host::HostArgs),
    /// Serve the live view of a finished run from its trace.csv and report.json.
    Replay(coordinator::replay_cmd::ReplayArgs),
    /// Run one agent in this process (how `run` starts its agents).
    #[command(hide = true)]
    Agent(agent::AgentArgs),
}

/// What the shared --tls-* flags mean on each command (their own help is the same
/// everywhere).
const RUN_TLS: &str = "TLS: the coordinator's own router needs all three --tls-* files. It then \
listens on tls/127.0.0.1:0 (or --listen, a tls/ endpoint), presents --tls-cert, accepts only \
clients whose certificate --tls-ca signed (mutual TLS), and hands the three files to its agents. \
The certificate must name the addresses clients dial (127.0.0.1 for its own agents). With \
--connect (a client of another router) the files are a client's: --tls-ca alone may do. \
Combines with --auth-file and --acl-file.";
const HOST_TLS: &str = "TLS: all three --tls-* files. This host's router listens on \
tls/127.0.0.1:0 (or --listen, a tls/ endpoint), presents --tls-cert to its agents and requires \
theirs (mutual TLS), joins --connect (a tls/ endpoint) presenting the same certificate, and hands \
the three files to its agents. Combines with --auth-file.";
const CLIENT_TLS: &str = "TLS: to watch a run over TLS (its endpoint is tls/…), give --tls-ca; \
a router with mutual TLS (every `run` and `host` over TLS) also wants --tls-cert and --tls-key \
signed by its CA.";

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Agent(args) => agent::main_with(args),
        command => {
            agent::init_tracing();
            match run(command) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::FAILURE
                }
            }
        }
    }
}

fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Simulate(args) => coordinator::simulate::simulate_command(&args).map(|_| ()),
        Command::Compare(args) => coordinator::compare::compare_command(&args).map(|_| ()),
        Command::Design(args) => coordinator::design_cmd::design_command(&args),
        Command::Generate(args) => coordinator::generate_cmd::generate_command(&args),
        Command::Run(args) => {
            let rt = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()?;
            rt.block_on(coordinator::engine::run_command(*args))
        }
        Command::Host(args) => {
            let rt = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()?;
            rt.block_on(coordinator::host::host_command(args))
        }
        Command::Replay(args) => {
            let rt = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(1)
                .enable_all()
                .build()?;
            rt.block_on(coordinator::replay_cmd::replay_command(args))
        }
        Command::Monitor(args) => {
            let rt = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(1)
                .enable_all()
                .build()?;
            rt.block_on(coordinator::monitor::monitor_command(args))
        }
        Command::Agent(_) => unreachable!("handled in main"),
    }
}
