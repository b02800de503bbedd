//! `coordinator monitor`: attaches to a running swarm and shows every agent's
//! events, rate, last sample and liveness in the terminal (`monitor::watch`), or
//! serves the live view of it (`--web`) or the Foxglove channels (`--foxglove`),
//! either or both (`monitor::views`).

use std::path::PathBuf;

use anyhow::Result;

use crate::foxglove::FoxgloveFlags;
use crate::monitor::{Attach, Table};
use crate::web::WebFlags;

/// Arguments of `coordinator monitor`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = super::run::CLIENT_TLS)]
pub struct Args {
    /// The run id to watch (default: any run on the endpoint; the most active is shown).
    #[arg(long)]
    pub run: Option<String>,
    /// The coordinator's endpoint, e.g. tcp/127.0.0.1:40123 (default: read from the
    /// newest live `run.json` under --out).
    #[arg(long)]
    pub connect: Option<String>,
    /// Where to look for `run.json` when --connect is not given.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Refresh period of the table, in milliseconds.
    #[arg(long, default_value_t = 500)]
    pub interval_ms: u64,
    /// Print the final counts as one JSON line instead of the final table.
    #[arg(long)]
    pub json: bool,
    /// Log in to a router run with `--auth-file` (the first `user:password` line).
    #[arg(long)]
    pub auth_file: Option<PathBuf>,
    /// Give up if no coordinator is seen within this many seconds.
    #[arg(long, default_value_t = 10.0)]
    pub attach_timeout_s: f64,
    #[command(flatten)]
    pub web: WebFlags,
    #[command(flatten)]
    pub foxglove: FoxgloveFlags,
    // TLS to the router (a tls/ endpoint): --tls-ca checks the router; a router with
    // mutual TLS (every `run` and `host` over TLS) also wants --tls-cert and
    // --tls-key, signed by its CA. Last: the flags carry their own help heading.
    #[command(flatten)]
    pub tls: agent::TlsArgs,
}

pub fn run(args: Args) -> Result<()> {
    let attach = Attach {
        run: args.run,
        connect: args.connect,
        out: args.out,
        auth_file: args.auth_file,
        tls: args.tls,
    };
    let table = Table {
        interval_ms: args.interval_ms,
        json: args.json,
        attach_timeout_s: args.attach_timeout_s,
    };
    net::runtime(1)?.block_on(async {
        if args.web.web.is_some() || args.foxglove.foxglove.is_some() {
            crate::monitor::views::serve(&attach, &args.web, &args.foxglove).await
        } else {
            crate::monitor::watch(&attach, table).await
        }
    })
}
