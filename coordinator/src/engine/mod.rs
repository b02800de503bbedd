//! `coordinator run`: the swarm over Zenoh, one OS process per agent.
//!
//! The coordinator opens a router session on loopback, and for each plan of the
//! selector spawns a fresh swarm of agent processes as its direct children, waits for
//! every liveliness token, supplies the leaders' targets, starts the run (lockstep:
//! paced instants, bit-identical to `simulate`; real time: every agent on its own
//! clock), counts every sample it sees on the wire, and writes the same `report.json`
//! as `simulate` plus the wire figures. Every child is killed and reaped on every exit
//! path (see [`crate::process::children`]); config errors fail before any process exists.

mod control;
mod failure;
mod fleet;
mod inbox;
mod lockstep;
mod plan;
mod realtime;
mod remote;
mod restart;
mod results;
mod router;
mod sequence;
mod setup;
mod slices;
mod state;

use std::future::Future;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Context, Result};
use design::config::{Plan, Swarm};
use report::Report;
use wire::keys::RunKeys;
use wire::Mode;

use crate::process::{children, Signals};

pub use failure::{id_list, RunFailure};
pub use router::open as open_router;

/// How the run is paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeArg {
    /// Virtual time paced by the coordinator: deterministic, equal to `simulate`.
    Lockstep,
    /// Every agent on its own wall clock (zero-order hold on samples).
    Realtime,
}

/// Arguments of `coordinator run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// Scenario file (TOML), e.g. configs/case1-state.toml.
    pub config: PathBuf,
    /// Which scenario: a name, `all`, a maneuver name, or a comma-separated chain.
    #[arg(long, default_value = "all")]
    pub scenario: String,
    #[arg(long, value_enum, default_value_t = ModeArg::Lockstep)]
    pub mode: ModeArg,
    /// Triggering rule (adaptive, static, dynamic, periodic, periodic-event,
    /// continuous), with the parameters of the file's [trigger] table; default: the
    /// file's `trigger.rule`. It reaches every agent in its slice.
    #[arg(long, value_name = "RULE")]
    pub trigger: Option<String>,
    /// Output directory (default: out/<config name>, as `simulate`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Zenoh endpoint the router listens on (port 0: chosen by the system) [default:
    /// tcp/127.0.0.1:0, or tls/127.0.0.1:0 with the --tls-* files]. Host daemons on other
    /// machines connect here: listen on an address they reach.
    #[arg(long, value_name = "ENDPOINT", conflicts_with = "connect")]
    pub listen: Option<String>,
    /// Use an existing Zenoh router (e.g. a stock `zenohd`) at this endpoint instead
    /// of embedding one: the coordinator and its local agents are its clients.
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Option<String>,
    /// Spread the agents over these host daemons (`coordinator host --name NAME`),
    /// as the scenario's [placement] says or round-robin; `local` is this process.
    /// Without it every agent is a child of this process.
    #[arg(long, value_delimiter = ',', value_name = "NAME,...")]
    pub hosts: Option<Vec<String>>,
    /// How long to wait for every host of --hosts to appear.
    #[arg(long, default_value_t = 30_000)]
    pub hosts_timeout_ms: u64,
    /// Zenoh user/password authentication: a file of `user:password` lines (zenoh's
    /// dictionary format). The router accepts only clients that log in with one of
    /// them; the agents use the first. Needed on any router reachable beyond loopback.
    #[arg(long)]
    pub auth_file: Option<PathBuf>,
    /// Zenoh access control on the router: a JSON5 file holding zenoh's
    /// `access_control` object (rules, subjects by user name, policies), e.g.
    /// configs/acl-observers.json5 (read-only observers beside the swarm's user).
    #[arg(long, requires = "auth_file", conflicts_with = "connect")]
    pub acl_file: Option<PathBuf>,
    /// Run the agents from this standalone `agent` binary instead of this executable.
    #[arg(long)]
    pub agent_bin: Option<PathBuf>,
    /// Real-time mode: wall-clock speed-up factor (one tick per dt / X).
    #[arg(long, default_value_t = 1.0)]
    pub speedup: f64,
    /// An agent silent this long is hung (lockstep: no StepDone; real time: no heartbeat).
    #[arg(long, default_value_t = 1000)]
    pub hang_timeout_ms: u64,
    /// How long to wait for every agent's liveliness token after spawning.
    #[arg(long, default_value_t = 60_000)]
    pub ready_timeout_ms: u64,
    /// Run id (default: a short unique string from the pid and the time).
    #[arg(long)]
    pub run_id: Option<String>,
    /// Write every K-th instant to the traces (the final state always); figures
    /// are drawn from at most about 4000 rows per agent whatever the length.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub trace_every: u64,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
    /// The formation counts as formed when every agent is within this fraction of the
    /// target formation's diameter (report.json's `formed`, from the agents' traces).
    #[arg(long, default_value_t = report::DEFAULT_TOLERANCE, value_parser = crate::tolerance::parse)]
    pub tolerance: f64,
    #[command(flatten)]
    pub network: crate::network_args::NetworkArgs,
    /// What to do when an agent process dies mid-run: `never` restart it (the run
    /// fails, naming it) or restart it `on-failure` for the same id, resuming from its
    /// last published sample (default: the scenario's recovery.restart, else never).
    #[arg(long, value_enum)]
    pub restart: Option<RestartArg>,
    /// Restarts allowed per agent with `--restart on-failure` (default: the
    /// scenario's recovery.max_restarts, else 3).
    #[arg(long)]
    pub max_restarts: Option<u32>,
    #[command(flatten)]
    pub web: crate::web::WebFlags,
    // TLS. The coordinator's own router needs all three files: it listens on tls/,
    // presents --tls-cert, and accepts only clients with a certificate signed by
    // --tls-ca (mutual TLS); its agents get the same files. With --connect (a
    // client of that router) --tls-ca alone may do.
    #[command(flatten)]
    pub tls: agent::TlsArgs,
}

/// `--restart`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RestartArg {
    Never,
    OnFailure,
}

/// A validated `run` command: everything checked before any process or socket.
pub struct Prepared {
    pub swarm: Swarm,
    pub plans: Vec<Plan>,
    pub out: PathBuf,
    pub base_run_id: String,
    pub mode: Mode,
    pub quiet: bool,
    /// The live view's URL (`--web`), for run.json.
    pub web: Option<String>,
    options: state::Options,
    hosts_timeout: Duration,
    /// The router's access control (`--acl-file`), checked.
    access_control: Option<String>,
    /// Where the embedded router listens (`--listen`, or its default).
    listen: String,
}

impl Prepared {
    pub fn mode_name(&self) -> &'static str {
        match self.mode {
            Mode::Lockstep => "lockstep",
            Mode::Realtime => "realtime",
        }
    }
}

/// Loads and checks everything the command needs; a config error fails here,
/// before any process exists.
pub fn prepare(args: &RunArgs) -> Result<Prepared> {
    let mut swarm = Swarm::load(&args.config)?;
    args.network.apply(&mut swarm)?;
    if let Some(rule) = &args.trigger {
        swarm.set_rule(rule)?;
    }
    let plans = swarm.plans(&args.scenario)?;
    if !args.quiet {
        crate::tolerance::print_warnings(&swarm);
    }
    if !(args.speedup.is_finite() && args.speedup > 0.0) {
        bail!("--speedup must be a positive number, not {}", args.speedup);
    }
    if args.hang_timeout_ms == 0 {
        bail!("--hang-timeout-ms must be positive");
    }
    let on_failure = match args.restart {
        Some(r) => r == RestartArg::OnFailure,
        None => swarm.recovery.restart_on_failure,
    };
    let max_restarts = if on_failure {
        args.max_restarts.unwrap_or(swarm.recovery.max_restarts)
    } else {
        0
    };
    let hosts = match &args.hosts {
        Some(names) => {
            let of_agent = swarm.placement.assign(names, swarm.n)?;
            Some(fleet::HostPlan {
                hosts: names.clone(),
                of_agent,
            })
        }
        None => None,
    };
    if max_restarts > 0 && hosts.as_ref().is_some_and(|h| !h.remote_hosts().is_empty()) {
        bail!(
            "--restart on-failure restarts only the coordinator's own agents: it cannot be \
             used with remote --hosts"
        );
    }
    let base_run_id = args.run_id.clone().unwrap_or_else(router::default_run_id);
    RunKeys::new(&base_run_id).map_err(anyhow::Error::msg)?;
    let mode = match args.mode {
        ModeArg::Lockstep => Mode::Lockstep,
        ModeArg::Realtime => Mode::Realtime,
    };
    let (program, subcommand) = children::agent_program(args.agent_bin.as_deref())?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::simulate::default_out(&swarm.name));
    let config = std::fs::canonicalize(&args.config)
        .with_context(|| format!("locating {}", args.config.display()))?;
    let auth_file = children::checked_auth_file(args.auth_file.as_deref())?;
    let access_control = args
        .acl_file
        .as_deref()
        .map(net::read_access_control)
        .transpose()?;
    let tls = args.tls.read()?;
    if args.connect.is_none() {
        router_tls_complete(tls.as_ref())?;
    }
    let listen = args.listen.clone().unwrap_or_else(|| {
        let proto = if tls.is_some() { "tls" } else { "tcp" };
        format!("{proto}/127.0.0.1:0")
    });
    let mutual = tls.as_ref().is_some_and(net::Tls::mutual);
    if args.connect.is_none() && auth_file.is_none() && !mutual && !is_loopback(&listen) {
        eprintln!(
            "coordinator: warning: listening on {listen} without --auth-file or --tls-ca: \
             anyone who reaches it can join the run's keys"
        );
    }
    Ok(Prepared {
        swarm,
        plans,
        out,
        base_run_id,
        mode,
        quiet: args.quiet,
        access_control,
        listen,
        web: None,
        options: state::Options {
            program,
            subcommand,
            config,
            trace_every: args.trace_every,
            endpoint: String::new(),
            mode,
            speedup: args.speedup,
            hang: Duration::from_millis(args.hang_timeout_ms),
            ready_timeout: Duration::from_millis(args.ready_timeout_ms),
            max_restarts,
            quiet: args.quiet,
            auth_file,
            tls,
            hosts,
            tolerance: args.tolerance,
        },
        hosts_timeout: Duration::from_millis(args.hosts_timeout_ms),
    })
}

/// A router of this program over TLS (`run` without `--connect`, `host`) needs every
/// file: its certificate to listen, and the CA with which its own agents check it —
/// and with which it then checks them (mutual TLS).
pub(crate) fn router_tls_complete(tls: Option<&net::Tls>) -> Result<()> {
    let Some(tls) = tls else {
        return Ok(());
    };
    if tls.identity.is_none() {
        bail!(
            "TLS on this router needs --tls-cert and --tls-key (what it presents to its clients)"
        );
    }
    if tls.ca.is_none() {
        bail!(
            "TLS on this router needs --tls-ca: its agents check the router's certificate \
             with it, and the router requires theirs (mutual TLS)"
        );
    }
    Ok(())
}

/// Whether a zenoh endpoint (`tcp/127.0.0.1:0`, `unixsock-stream/...`) is reachable
/// from this host only.
fn is_loopback(endpoint: &str) -> bool {
    let Some((proto, rest)) = endpoint.split_once('/') else {
        return false;
    };
    if proto.starts_with("unixsock") {
        return true;
    }
    let host = rest.rsplit_once(':').map_or(rest, |(h, _)| h);
    let host = host.trim_start_matches('[').trim_end_matches(']');
    host == "localhost"
        || host
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

/// `coordinator run`: prepare, open the router, run every plan until done or until
/// SIGINT/SIGTERM.
pub async fn run_command(args: RunArgs) -> Result<()> {
    let mut prepared = prepare(&args)?;
    if std::env::var_os("ZENOH_RUNTIME").is_some() {
        // The agents' one-worker layout starves a router under load (zenoh closes
        // links it cannot push to); it is meant for the agents only.
        eprintln!("coordinator: warning: ZENOH_RUNTIME is set and applies to the router too");
    }
    let (session, endpoint) = match &args.connect {
        Some(endpoint) => {
            let session = router::connect(
                endpoint,
                prepared.options.auth_file.as_deref(),
                prepared.options.tls.as_ref(),
            )
            .await?;
            eprintln!(
                "coordinator: run {} on the router at {endpoint}",
                prepared.base_run_id
            );
            (session, endpoint.clone())
        }
        None => {
            let (session, endpoint) = router::open_with(
                &prepared.listen,
                prepared.swarm.n,
                prepared.options.auth_file.as_deref(),
                prepared.access_control.clone(),
                prepared.options.tls.clone(),
            )
            .await?;
            eprintln!(
                "coordinator: run {} listening on {endpoint}",
                prepared.base_run_id
            );
            (session, endpoint)
        }
    };
    let config = prepared.options.config.clone();
    let web = crate::web::LiveWeb::for_run(&args.web, &prepared, &config, &session).await?;
    prepared.web = web.as_ref().map(|w| w.url.clone());
    // One listener for the run and the linger after it: a Ctrl-C between the two is
    // not lost.
    let mut signals = Signals::new();
    let result = run_on(&prepared, &session, &endpoint, signals.recv()).await;
    if let Some(web) = web {
        web.end(
            result.as_ref().err().map(|e| format!("{e:#}")),
            &mut signals,
        )
        .await;
    }
    let _ = tokio::time::timeout(Duration::from_secs(1), session.close()).await;
    result.map(|_| ())
}

/// Runs every plan of `prepared` on the router `session` listening on `endpoint`,
/// one fresh swarm after the other, until done or until `shutdown` resolves (with
/// the signal's name): then every agent is killed and reaped and the run fails.
pub async fn run_on(
    prepared: &Prepared,
    session: &zenoh::Session,
    endpoint: &str,
    shutdown: impl Future<Output = &'static str>,
) -> Result<Vec<Report>> {
    let run = async {
        if let Some(hosts) = &prepared.options.hosts {
            let remote = hosts.remote_hosts();
            if !remote.is_empty() {
                if !prepared.quiet {
                    eprintln!("coordinator: waiting for hosts {}", remote.join(", "));
                }
                remote::wait_hosts(session, &remote, prepared.hosts_timeout).await?;
            }
        }
        sequence::run_plans(prepared, session, endpoint).await
    };
    tokio::select! {
        biased;
        name = shutdown => Err(anyhow::anyhow!("interrupted by {name}; every agent was stopped")),
        r = run => r,
    }
}

#[cfg(test)]
mod tests {
    use super::is_loopback;

    #[test]
    fn loopback_endpoints() {
        for e in [
            "tcp/127.0.0.1:0",
            "tcp/localhost:7447",
            "tcp/[::1]:7447",
            "unixsock-stream//tmp/s",
        ] {
            assert!(is_loopback(e), "{e}");
        }
        for e in [
            "tcp/0.0.0.0:7447",
            "tcp/10.1.2.3:7447",
            "tcp/[::]:1",
            "nonsense",
        ] {
            assert!(!is_loopback(e), "{e}");
        }
    }
}
