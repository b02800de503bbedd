//! `coordinator chaos CONFIG`: a real-time run with `--restart on-failure` for
//! `--seconds`, struck by the seeded faults of `--faults`; writes `chaos.json` in the
//! output directory and exits nonzero if any end check fails (see `crate::chaos`).

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Result};

use super::flags::{tolerance, ScenarioFlags};
use crate::chaos::{self, ChaosOptions};
use crate::engine::RunOptions;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioFlags,
    /// Wall-clock length of the run, s (the plan is stretched or cut to it).
    #[arg(long, default_value_t = 60.0)]
    pub seconds: f64,
    /// Seed of the faults' times, victims, stop lengths and loss bursts.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Faults and their mean rates (N/s, N/min, N/h; a kind alone is 1/min): kill
    /// (SIGKILL, restarted), stop (SIGSTOP then SIGCONT within 15–35 % of the hang
    /// timeout: survived, no restart), hang (SIGSTOP until the hang timeout catches
    /// it: killed and restarted), loss (a burst of 1–3 s losing 50–100 % of the
    /// samples on every link, drawn before the run into the channel model); with
    /// --hosts-netns also link (a host's veth down, alternately for 15–35 % of the
    /// hang timeout, survived, and for 1.5–2× it, its agents found silent, killed
    /// there and restarted) and host (a host daemon SIGKILLed with its agents,
    /// started again after 1–3 s: its agents restarted there).
    #[arg(
        long,
        default_value = "kill=2/min,stop=2/min,hang=1/min",
        value_name = "SPEC"
    )]
    pub faults: String,
    /// Real time: wall-clock speed-up factor.
    #[arg(long, default_value_t = 1.0)]
    pub speedup: f64,
    /// An agent silent this long is hung (then killed and restarted), ms.
    #[arg(long, default_value_t = 3000)]
    pub hang_timeout_ms: u64,
    /// How long a (re)started agent may take to be ready, ms.
    #[arg(long, default_value_t = 30_000)]
    pub ready_timeout_ms: u64,
    /// Restarts per agent [default: the number of kill, hang, link and host faults
    /// planned, so the budget lasts even if every one strikes the same agent].
    #[arg(long)]
    pub max_restarts: Option<u32>,
    /// Triggering rule replacing the file's.
    #[arg(long)]
    pub trigger: Option<String>,
    /// Run the agents on K host daemons (`coordinator host`, named h1…hK), each in a
    /// network namespace of its own joined to the coordinator's by a veth pair on a
    /// bridge (10.78.0.0/24, inside the namespaces only); the agents go round-robin
    /// (or as the file's [placement] says). The namespaces are made for the run and
    /// removed after it (`leftovers` checks). Needs root. Needed by link and host.
    #[arg(long, value_name = "K")]
    pub hosts_netns: Option<usize>,
    /// How long a host lost mid-run may take to be back before the run fails naming
    /// it and its agents, ms.
    #[arg(long, default_value_t = 20_000)]
    pub host_back_ms: u64,
    /// Zenoh endpoint the router listens on [default: tcp/127.0.0.1:0]; a
    /// `unixsock-stream/PATH` socket must be gone after the run (`leftovers`).
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Option<String>,
    /// Output directory [default: out/<config name>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// A standalone `agent` binary instead of this executable.
    #[arg(long)]
    pub agent_bin: Option<PathBuf>,
    /// Every K-th instant in the agents' traces.
    #[arg(long, default_value_t = 10)]
    pub trace_every: u64,
    /// `formed` tolerance, a fraction of the formation's diameter.
    #[arg(long, default_value_t = report::DEFAULT_TOLERANCE, value_parser = tolerance)]
    pub tolerance: f64,
    /// No progress bar or tables (the checks are still printed).
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(args: Args) -> Result<()> {
    let rates = chaos::parse_faults(&args.faults)?;
    let options = ChaosOptions {
        run: RunOptions {
            config: args.scenario.config.clone(),
            scenario: args.scenario.selector(),
            trigger: args.trigger.clone(),
            network: args.scenario.network.overrides(),
            out: args.out.clone(),
            listen: args.listen.clone(),
            agent_bin: args.agent_bin.clone(),
            speedup: args.speedup,
            hang_timeout: Duration::from_millis(args.hang_timeout_ms),
            ready_timeout: Duration::from_millis(args.ready_timeout_ms),
            trace_every: args.trace_every,
            quiet: args.quiet,
            tolerance: args.tolerance,
            max_restarts: args.max_restarts,
            host_back: Some(Duration::from_millis(args.host_back_ms)),
            ..RunOptions::default()
        },
        scenario_given: args.scenario.scenario.is_some(),
        seconds: args.seconds,
        seed: args.seed,
        rates,
        hosts_netns: args.hosts_netns,
    };
    let outcome = chaos::run(options)?;
    let r = &outcome.report;
    let t = &r.totals;
    let ms = |x: Option<f64>| x.map_or("-".to_owned(), |v| format!("{v:.0} ms"));
    println!(
        "chaos: {} faults in {:.0} s ({:.1}/min: {}), {} detected, {} restarts; detection p50 \
         {} p99 {}; rejoin p50 {} p99 {}; events {} counted, {} reported",
        t.injected.values().sum::<usize>(),
        r.seconds,
        t.faults_per_minute,
        t.injected
            .iter()
            .map(|(k, n)| format!("{n} {}", k.name()))
            .collect::<Vec<_>>()
            .join(", "),
        t.detected,
        t.restarts,
        ms(t.detection.p50_ms),
        ms(t.detection.p99_ms),
        ms(t.rejoin.p50_ms),
        ms(t.rejoin.p99_ms),
        t.events_counted,
        t.events_reported,
    );
    for c in &r.checks {
        println!(
            "  {} {:<10} {}",
            if c.ok { "ok  " } else { "FAIL" },
            c.name,
            c.detail
        );
    }
    println!("chaos report: {}", outcome.path.display());
    let failed: Vec<&str> = r.checks.iter().filter(|c| !c.ok).map(|c| c.name).collect();
    if !failed.is_empty() {
        bail!(
            "chaos: {} check(s) failed: {} (see {})",
            failed.len(),
            failed.join(", "),
            outcome.path.display()
        );
    }
    Ok(())
}
