//! The command line of one agent process, shared by the standalone `agent` binary
//! and the coordinator's hidden `coordinator agent` subcommand; and the TLS flags,
//! which every command that opens a Zenoh session shares (`agent`, `run`, `host`,
//! `monitor`), so that they mean the same everywhere.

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
    /// Exit as soon as the parent process dies (the coordinator): killed by the
    /// kernel when it does (`PR_SET_PDEATHSIG`).
    #[arg(long)]
    pub exit_with_parent: bool,
    /// With --exit-with-parent: the pid of the process that started this one; the
    /// agent stops at once if its parent is already another (it died during the
    /// spawn, before the kernel could be told).
    #[arg(long, requires = "exit_with_parent")]
    pub parent_pid: Option<u32>,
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
    /// External plant: how long to wait for a measurement (the first one, each
    /// lockstep instant's, and in real time the longest silence).
    #[arg(long, default_value_t = 10_000)]
    pub plant_timeout_ms: u64,
    // TLS to the router (--connect is then a tls/HOST:PORT endpoint).
    #[command(flatten)]
    pub tls: TlsArgs,
}

/// `--tls-ca`, `--tls-cert`, `--tls-key`: zenoh's TLS transport (endpoints
/// `tls/HOST:PORT`). Checked once ([`TlsArgs::read`]) before any session or process.
#[derive(Debug, Clone, Default, clap::Args)]
#[command(next_help_heading = "TLS (zenoh transport_tls, endpoints tls/HOST:PORT)")]
pub struct TlsArgs {
    /// The CA certificate (PEM) that signed the swarm's certificates. A client checks
    /// its router's certificate against it (that certificate must name the address
    /// dialled, as an IP or DNS subject alternative name, e.g. 127.0.0.1); a router
    /// given it accepts only clients that present a certificate it signed (mutual TLS).
    #[arg(long, value_name = "FILE")]
    pub tls_ca: Option<PathBuf>,
    /// This process's certificate (PEM, the leaf first), with --tls-key: a router
    /// presents it to its clients; a client, or a router joining another, presents
    /// it to a router that asks for one (mutual TLS).
    #[arg(long, value_name = "FILE", requires = "tls_key")]
    pub tls_cert: Option<PathBuf>,
    /// The private key (PEM: PKCS#8, PKCS#1 or SEC1) of --tls-cert.
    #[arg(long, value_name = "FILE", requires = "tls_cert")]
    pub tls_key: Option<PathBuf>,
}

impl TlsArgs {
    /// The files, read and checked (None without any of the flags); an error names
    /// the file and what is wrong with it.
    pub fn read(&self) -> Result<Option<net::Tls>, net::NetError> {
        net::Tls::read(
            self.tls_ca.as_deref(),
            self.tls_cert.as_deref(),
            self.tls_key.as_deref(),
        )
    }

    /// Whether any of the flags was given.
    pub fn any(&self) -> bool {
        self.tls_ca.is_some() || self.tls_cert.is_some() || self.tls_key.is_some()
    }
}

/// The flags that hand checked TLS files on to a child process (an agent).
pub fn tls_flags(tls: &net::Tls) -> Vec<std::ffi::OsString> {
    let mut out = Vec::new();
    if let Some(ca) = &tls.ca {
        out.push("--tls-ca".into());
        out.push(ca.clone().into_os_string());
    }
    if let Some(id) = &tls.identity {
        out.push("--tls-cert".into());
        out.push(id.cert.clone().into_os_string());
        out.push("--tls-key".into());
        out.push(id.key.clone().into_os_string());
    }
    out
}
