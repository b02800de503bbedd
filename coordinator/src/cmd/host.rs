//! `coordinator host`: a host daemon, a router on this machine joined to the
//! coordinator's, which starts the agents `run --hosts` places here (the daemon
//! itself is `host`).

use std::path::PathBuf;

use anyhow::Result;

use crate::host::HostConfig;

/// Arguments of `coordinator host`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = HOST_TLS)]
pub struct Args {
    /// The router to join: the coordinator's endpoint (`coordinator run --listen`) or
    /// a `zenohd`'s, e.g. tcp/192.168.1.10:7447 (tls/… with the --tls-* files).
    /// Retried until it is up.
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: String,
    /// Where this host's own router listens; its agents connect here [default:
    /// tcp/127.0.0.1:0, or tls/127.0.0.1:0 with the --tls-* files].
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Option<String>,
    /// The name `run --hosts` uses for this host (default: the machine's hostname).
    #[arg(long)]
    pub name: Option<String>,
    /// Where the agents write their traces and logs, one directory per run
    /// (default: out/host-<name>).
    #[arg(long)]
    pub dir: Option<PathBuf>,
    /// Zenoh user/password file (`user:password` lines): this host's router accepts
    /// only those, and logs in to the --connect router with the first, as do its agents.
    #[arg(long)]
    pub auth_file: Option<PathBuf>,
    /// Zenoh access control on this host's router (a JSON5 file with zenoh's
    /// `access_control` object), as `run --acl-file`.
    #[arg(long, requires = "auth_file")]
    pub acl_file: Option<PathBuf>,
    /// Run the agents from this standalone `agent` binary instead of this executable.
    #[arg(long)]
    pub agent_bin: Option<PathBuf>,
    // TLS: all three files. This host's router listens on tls/, presents
    // --tls-cert to its agents and requires theirs (signed by --tls-ca: mutual TLS),
    // and joins --connect (a tls/ endpoint) presenting the same certificate; its
    // agents get the same files.
    #[command(flatten)]
    pub tls: agent::TlsArgs,
}

/// What the --tls-* flags mean on `host`.
const HOST_TLS: &str = "TLS: all three --tls-* files. This host's router listens on \
tls/127.0.0.1:0 (or --listen, a tls/ endpoint), presents --tls-cert to its agents and requires \
theirs (mutual TLS), joins --connect (a tls/ endpoint) presenting the same certificate, and hands \
the three files to its agents. Combines with --auth-file.";

pub fn run(args: Args) -> Result<()> {
    let config = HostConfig {
        connect: args.connect,
        listen: args.listen,
        name: args.name,
        dir: args.dir,
        auth_file: args.auth_file,
        acl_file: args.acl_file,
        agent_bin: args.agent_bin,
        tls: args.tls,
    };
    net::runtime(2)?.block_on(crate::host::start(config))
}
