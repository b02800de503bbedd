//! What the run engine needs to know, as plain values with defaults: the options
//! of one `coordinator run`, whoever starts it.
//!
//! Why this exists: the command line (`cmd/run.rs`) is one way to start a run;
//! `compare`, the tests and the benches are others. They set the few fields they
//! care about on [`RunOptions::default`] instead of building a CLI struct, so a new
//! `run` flag touches only `cmd/run.rs` and this file.

use std::path::PathBuf;
use std::time::Duration;

use design::config::NetworkOverrides;
use wire::Mode;

/// The options of one run (every plan of a selector, one fresh swarm each).
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The scenario file.
    pub config: PathBuf,
    /// A scenario name, `all`, a maneuver name or a comma-separated chain.
    pub scenario: String,
    pub mode: Mode,
    /// The triggering rule replacing the file's `trigger.rule`.
    pub trigger: Option<String>,
    /// The channel model replacing the file's `[network]` defaults.
    pub network: NetworkOverrides,
    /// Output directory (default: out/<config name>).
    pub out: Option<PathBuf>,
    /// Where the embedded router listens (default: tcp/127.0.0.1:0, tls/ with TLS).
    pub listen: Option<String>,
    /// An existing router to join instead of embedding one.
    pub connect: Option<String>,
    /// Host daemons to spread the agents over (`local` is this process).
    pub hosts: Option<Vec<String>>,
    pub hosts_timeout: Duration,
    /// Under restarts, how long a host lost mid-run may take to be back
    /// (`--host-back-ms`; default: `hosts_timeout`).
    pub host_back: Option<Duration>,
    /// Zenoh `user:password` file of the router and the agents.
    pub auth_file: Option<PathBuf>,
    /// Zenoh access control (JSON5) on the embedded router.
    pub acl_file: Option<PathBuf>,
    /// A standalone `agent` binary instead of this executable.
    pub agent_bin: Option<PathBuf>,
    /// Real time: wall-clock speed-up factor.
    pub speedup: f64,
    /// An agent silent this long is hung.
    pub hang_timeout: Duration,
    /// How long to wait for every agent's liveliness token.
    pub ready_timeout: Duration,
    /// Run id (default: a short unique string from the pid and the time).
    pub run_id: Option<String>,
    /// Every K-th instant in the traces.
    pub trace_every: u64,
    pub quiet: bool,
    /// `formed` tolerance, a fraction of the target formation's diameter.
    pub tolerance: f64,
    /// Restart dead agents (`Some(true)`), never (`Some(false)`), or as the
    /// scenario's `recovery.restart` says (`None`).
    pub restart_on_failure: Option<bool>,
    /// Restarts per agent (default: the scenario's `recovery.max_restarts`).
    pub max_restarts: Option<u32>,
    pub tls: agent::TlsArgs,
    /// `--record FILE.mcap`: every plan's recording (one file per plan, see
    /// `crate::recording::plan_path`).
    pub record: Option<PathBuf>,
    /// One external plant process per agent, from this template (`--plant-cmd`;
    /// `process/plants.rs` lists the placeholders); with it, a file without an
    /// external plant runs every agent on one.
    pub plant_cmd: Option<String>,
    /// How long an agent waits for its external plant's measurement
    /// (`--plants-timeout-ms`).
    pub plants_timeout: Duration,
    /// Real time: when the swarm cannot keep the rate (`engine/pace.rs`), carry on
    /// and report the lag (`--allow-overload`) instead of stopping the run.
    pub allow_overload: bool,
    /// Told what the engine notices and does while a plan runs (`coordinator chaos`).
    pub observer: Option<super::observe::Observer>,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            config: PathBuf::new(),
            scenario: "all".to_owned(),
            mode: Mode::Lockstep,
            trigger: None,
            network: NetworkOverrides::default(),
            out: None,
            listen: None,
            connect: None,
            hosts: None,
            hosts_timeout: Duration::from_secs(30),
            host_back: None,
            auth_file: None,
            acl_file: None,
            agent_bin: None,
            speedup: 1.0,
            hang_timeout: Duration::from_secs(1),
            ready_timeout: Duration::from_secs(60),
            run_id: None,
            trace_every: 1,
            quiet: false,
            tolerance: report::DEFAULT_TOLERANCE,
            restart_on_failure: None,
            max_restarts: None,
            tls: agent::TlsArgs::default(),
            record: None,
            plant_cmd: None,
            plants_timeout: Duration::from_secs(10),
            allow_overload: false,
            observer: None,
        }
    }
}
