//! `coordinator run`: one OS process per agent over Zenoh. This file holds the flags
//! and the command's own steps (the router, the live views, the signals); the run
//! itself is the engine's (`engine::prepare`, `engine::run_on`).

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Result;
use wire::Mode;

use super::flags::ScenarioFlags;
use crate::engine::{self, RunOptions};
use crate::foxglove::{FoxgloveFlags, LiveFoxglove};
use crate::process::Signals;
use crate::web::LiveWeb;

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
#[command(after_help = RUN_TLS)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioFlags,
    #[arg(long, value_enum, default_value_t = ModeArg::Lockstep)]
    pub mode: ModeArg,
    #[arg(long, value_name = "RULE", help = crate::scenario::trigger_help())]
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
    /// With --restart on-failure, how long a host lost mid-run may take to be back
    /// (then its agents are restarted there) before the run fails naming it, ms
    /// [default: --hosts-timeout-ms].
    #[arg(long, value_name = "MS")]
    pub host_back_ms: Option<u64>,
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
    /// Real time: carry on when the machine cannot keep the rate, and report the lag
    /// (report.json's `pace`, the summary). Without it, a swarm that keeps under 90 %
    /// of the rate asked with its messages late, for two 2-s windows in a row (or
    /// while an agent is silent for the hang timeout), is stopped and the run fails
    /// naming the rate it reached. While it is behind, an
    /// agent is hung only after 10 s of silence, or --hang-timeout-ms plus the swarm's
    /// recent p99 lag if longer.
    #[arg(long)]
    pub allow_overload: bool,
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
    #[arg(long, default_value_t = report::DEFAULT_TOLERANCE, value_parser = super::flags::tolerance)]
    pub tolerance: f64,
    /// What to do when an agent process dies mid-run: `never` restart it (the run
    /// fails, naming it) or restart it `on-failure` for the same id, resuming from its
    /// last published sample, on its own host (a host daemon lost mid-run: all its
    /// agents, once it is back) (default: the scenario's recovery.restart, else never).
    #[arg(long, value_enum)]
    pub restart: Option<RestartArg>,
    /// Restarts allowed per agent with `--restart on-failure` (default: the
    /// scenario's recovery.max_restarts, else 3).
    #[arg(long)]
    pub max_restarts: Option<u32>,
    /// One external plant process per agent (docs/plant.md), started from this
    /// template through `sh -c`: {endpoint}, {run}, {agent}, {config} and {initial}
    /// (the agent's initial state, comma-separated) are replaced. Without an external
    /// plant in the file, every agent then uses one. Without the flag, agents on an
    /// external plant wait for plants started by someone else.
    #[arg(long, value_name = "TEMPLATE")]
    pub plant_cmd: Option<String>,
    /// How long an agent waits for its external plant's measurement (its first one,
    /// each lockstep instant's, the longest silence in real time), in ms.
    #[arg(long, default_value_t = 10_000)]
    pub plants_timeout_ms: u64,
    #[command(flatten)]
    pub web: crate::web::WebFlags,
    #[command(flatten)]
    pub foxglove: FoxgloveFlags,
    // TLS. The coordinator's own router needs all three files: it listens on tls/,
    // presents --tls-cert, and accepts only clients with a certificate signed by
    // --tls-ca (mutual TLS); its agents get the same files. With --connect (a
    // client of that router) --tls-ca alone may do.
    #[command(flatten)]
    pub tls: agent::TlsArgs,
    #[arg(long, value_name = "FILE.mcap", help = crate::recording::RECORD_HELP)]
    pub record: Option<PathBuf>,
}

/// `--restart`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RestartArg {
    Never,
    OnFailure,
}

/// What the --tls-* flags mean on `run`.
const RUN_TLS: &str = "TLS: the coordinator's own router needs all three --tls-* files. It then \
listens on tls/127.0.0.1:0 (or --listen, a tls/ endpoint), presents --tls-cert, accepts only \
clients whose certificate --tls-ca signed (mutual TLS), and hands the three files to its agents. \
The certificate must name the addresses clients dial (127.0.0.1 for its own agents). With \
--connect (a client of another router) the files are a client's: --tls-ca alone may do. \
Combines with --auth-file and --acl-file.";

/// What the --tls-* flags mean on a client of a run's router (`monitor`).
pub const CLIENT_TLS: &str = "TLS: to watch a run over TLS (its endpoint is tls/…), give \
--tls-ca; a router with mutual TLS (every `run` and `host` over TLS) also wants --tls-cert and \
--tls-key signed by its CA.";

impl Args {
    /// The engine's options of these flags.
    pub fn options(&self) -> RunOptions {
        RunOptions {
            config: self.scenario.config.clone(),
            scenario: self.scenario.selector(),
            mode: match self.mode {
                ModeArg::Lockstep => Mode::Lockstep,
                ModeArg::Realtime => Mode::Realtime,
            },
            trigger: self.trigger.clone(),
            network: self.scenario.network.overrides(),
            out: self.out.clone(),
            listen: self.listen.clone(),
            connect: self.connect.clone(),
            hosts: self.hosts.clone(),
            hosts_timeout: Duration::from_millis(self.hosts_timeout_ms),
            host_back: self.host_back_ms.map(Duration::from_millis),
            auth_file: self.auth_file.clone(),
            acl_file: self.acl_file.clone(),
            agent_bin: self.agent_bin.clone(),
            speedup: self.speedup,
            hang_timeout: Duration::from_millis(self.hang_timeout_ms),
            ready_timeout: Duration::from_millis(self.ready_timeout_ms),
            run_id: self.run_id.clone(),
            trace_every: self.trace_every,
            quiet: self.quiet,
            tolerance: self.tolerance,
            restart_on_failure: self.restart.map(|r| r == RestartArg::OnFailure),
            max_restarts: self.max_restarts,
            tls: self.tls.clone(),
            record: self.record.clone(),
            plant_cmd: self.plant_cmd.clone(),
            plants_timeout: Duration::from_millis(self.plants_timeout_ms),
            allow_overload: self.allow_overload,
            observer: None,
        }
    }
}

/// Prepares, opens the router, runs every plan until done or until SIGINT/SIGTERM.
pub fn run(args: Args) -> Result<()> {
    let options = args.options();
    net::runtime(2)?.block_on(async {
        let mut prepared = engine::prepare(&options)?;
        let (session, endpoint) = engine::open_session(&prepared).await?;
        let config = prepared.config().to_path_buf();
        // Both servers bind here, before any agent exists: an address in use fails
        // the command with nothing spawned.
        let fox = LiveFoxglove::for_run(&args.foxglove, &prepared, &config, &session).await?;
        let web = LiveWeb::for_run(&args.web, &prepared, &config, &session).await?;
        prepared.web = web.as_ref().map(|w| w.url.clone());
        prepared.foxglove = fox.as_ref().map(|f| f.url.clone());
        // One listener for the run and the linger after it: a Ctrl-C between the two
        // is not lost.
        let mut signals = Signals::new();
        let result = engine::run_on(&prepared, &session, &endpoint, signals.recv()).await;
        let failure = result.as_ref().err().map(|e| format!("{e:#}"));
        if let Some(fox) = &fox {
            fox.finish(failure.clone());
        }
        if let Some(web) = web {
            web.end(failure, &mut signals).await;
        }
        if let Some(fox) = fox {
            fox.end().await;
        }
        let _ = tokio::time::timeout(Duration::from_secs(1), session.close()).await;
        result.map(|_| ())
    })
}
