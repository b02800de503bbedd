//! The command line of one agent process, shared by the standalone `agent` binary
//! and the coordinator's hidden `coordinator agent` subcommand.

use std::path::PathBuf;

/// Arguments of one agent process (the coordinator passes all of them). The agent
/// never reads the scenario file: it asks the coordinator for its own slice of it
/// (gains, neighbour weights, initial state, trigger and adaptive parameters).
#[derive(Debug, Clone, clap::Args)]
pub struct AgentArgs {
    /// This agent's id, 1-based as in the paper.
    #[arg(long)]
    pub id: usize,
    /// Run id: the second chunk of every key of the run.
    #[arg(long)]
    pub run: String,
    /// Zenoh endpoint of the coordinator's router, e.g. tcp/127.0.0.1:40123.
    #[arg(long)]
    pub connect: String,
    /// Directory for this run's results; the agent writes `DIR/trace/agent-<id>.csv`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write every K-th instant to the trace (the final state always).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub trace_every: u64,
    /// Exit as soon as the parent process changes (the coordinator died).
    #[arg(long)]
    pub exit_with_parent: bool,
    /// How long to wait for a neighbour's sample, in ms.
    #[arg(long, default_value_t = 5000)]
    pub sample_timeout_ms: u64,
    /// How long to wait for the coordinator's next message before giving up, in ms.
    #[arg(long, default_value_t = 120_000)]
    pub idle_timeout_ms: u64,
    /// Real-time mode: the longest silence towards the coordinator, in ms; a
    /// heartbeat goes out when nothing else was published for a third of it.
    #[arg(long, default_value_t = 1000)]
    pub hang_timeout_ms: u64,
    /// Authenticate to the router with the first `user:password` line of this file
    /// (zenoh's user/password dictionary format; see the coordinator's `--auth-file`).
    #[arg(long)]
    pub auth_file: Option<PathBuf>,
    /// How long to keep trying to reach the router (and get this agent's slice of
    /// the scenario) at start, in ms.
    #[arg(long, default_value_t = 10_000)]
    pub connect_timeout_ms: u64,
}
