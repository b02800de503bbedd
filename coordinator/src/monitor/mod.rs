//! `coordinator monitor`: attaches to a running swarm over Zenoh and shows, refreshed
//! in the terminal, every agent's event count, its rate over the last second, the
//! age of its last sample and whether it is alive — this project's `ros2 topic hz`.
//!
//! It only subscribes (samples and liveliness); it publishes nothing and declares no
//! token, so it never disturbs the run. It exits when the coordinators it saw are
//! gone (printing the final table), or on Ctrl-C.

pub mod discover;
mod state;
mod view;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use wire::keys::{self, RunKeys};
use zenoh::sample::SampleKind;

use state::MonitorState;

#[derive(Debug, Clone, clap::Args)]
pub struct MonitorArgs {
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
    pub web: crate::web::WebFlags,
    // TLS to the router (a tls/ endpoint): --tls-ca checks the router; a router with
    // mutual TLS (every `run` and `host` over TLS) also wants --tls-cert and
    // --tls-key, signed by its CA. Last: the flags carry their own help heading.
    #[command(flatten)]
    pub tls: agent::TlsArgs,
}

pub async fn monitor_command(args: MonitorArgs) -> Result<()> {
    if args.web.web.is_some() {
        return crate::web::monitor_web(&args).await;
    }
    let (endpoint, run) = match (&args.connect, &args.run) {
        (Some(e), r) => (e.clone(), r.clone()),
        (None, r) => {
            let (e, id) = discover(&args.out)?;
            (e, r.clone().or(Some(id)))
        }
    };
    let credentials = match &args.auth_file {
        Some(path) => Some(net::read_credentials(path)?),
        None => None,
    };
    let tls = args.tls.read()?;
    let config = net::client_config_tls(&endpoint, 2000, credentials.as_ref(), tls.as_ref())?;
    let session = net::open(config)
        .await
        .with_context(|| format!("connecting to {endpoint}"))?;
    let pattern = match &run {
        Some(id) => RunKeys::new(id).map_err(anyhow::Error::msg)?.all_samples(),
        None => keys::any_run_samples(),
    };
    let state = Arc::new(Mutex::new(MonitorState::default()));

    let st = state.clone();
    let _samples = session
        .declare_subscriber(pattern)
        .callback(move |sample| {
            let key = sample.key_expr().as_str().to_owned();
            let Some((run, id, _)) = keys::parse_agent_key(&key) else {
                return;
            };
            let bytes = sample.payload().to_bytes();
            let now = Instant::now();
            let mut st = st.lock().unwrap_or_else(|e| e.into_inner());
            match wire::decode_sample_any(&bytes) {
                Ok(m) if m.agent as usize == id => {
                    st.on_sample(&run, id, m.events, m.instant, m.initial, now)
                }
                _ => st.on_malformed(&run),
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("subscribing to samples: {e}"))?;

    let alive_pattern = match &run {
        Some(id) => RunKeys::new(id).map_err(anyhow::Error::msg)?.all_alive(),
        None => keys::any_run_alive(),
    };
    let st = state.clone();
    let _alive = session
        .liveliness()
        .declare_subscriber(alive_pattern)
        .history(true)
        .callback(move |sample| {
            let key = sample.key_expr().as_str();
            let alive = sample.kind() == SampleKind::Put;
            let Some(run) = keys::parse_run(key).map(str::to_owned) else {
                return;
            };
            let now = Instant::now();
            let mut st = st.lock().unwrap_or_else(|e| e.into_inner());
            if keys::is_alive_coordinator(key) {
                st.on_coordinator_alive(&run, alive, now);
            } else if let Some(id) = keys::parse_alive_agent(key) {
                st.on_agent_alive(&run, id, alive, now);
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("subscribing to liveliness: {e}"))?;

    let tty = std::io::stdout().is_terminal();
    let started = Instant::now();
    let mut tick = tokio::time::interval(Duration::from_millis(args.interval_ms.max(50)));
    let ctrl_c = tokio::signal::ctrl_c();
    tokio::pin!(ctrl_c);
    loop {
        tokio::select! {
            _ = &mut ctrl_c => break,
            _ = tick.tick() => {}
        }
        let st = state.lock().unwrap_or_else(|e| e.into_inner()).clone();
        if st.all_done() {
            break;
        }
        if !st.runs.values().any(|r| r.coordinator_seen)
            && started.elapsed().as_secs_f64() > args.attach_timeout_s
        {
            bail!(
                "no coordinator seen on {endpoint} within {} s{}",
                args.attach_timeout_s,
                run.as_deref()
                    .map(|r| format!(" for run {r}"))
                    .unwrap_or_default()
            );
        }
        if tty {
            if let Some((id, view)) = st.current() {
                print!("\x1b[2J\x1b[H{}", view::table(id, view, Instant::now()));
            }
        }
    }
    // Let samples already on the link arrive before the final count.
    tokio::time::sleep(Duration::from_millis(200)).await;
    let st = state.lock().unwrap_or_else(|e| e.into_inner()).clone();
    match st.current() {
        Some((id, view)) if args.json => println!("{}", view::final_json(id, view)),
        Some((id, view)) => print!("{}", view::table(id, view, Instant::now())),
        None => println!("no agents seen"),
    }
    let _ = session.close().await;
    Ok(())
}

/// The endpoint and run id of the newest `run.json` under `out` whose coordinator is
/// still alive.
fn discover(out: &Path) -> Result<(String, String)> {
    let found = discover::newest_live_run(out, |v| {
        v["endpoint"].is_string() && v["run_id"].is_string()
    });
    match found {
        Some((_, v)) => Ok((
            v["endpoint"].as_str().unwrap_or_default().to_owned(),
            v["run_id"].as_str().unwrap_or_default().to_owned(),
        )),
        None => bail!(
            "no running swarm found under {} (no run.json of a live coordinator); pass --connect ENDPOINT",
            out.display()
        ),
    }
}
