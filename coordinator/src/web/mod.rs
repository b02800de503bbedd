//! The live view: `--web` on `run` and `monitor` serves a page (on 127.0.0.1, port
//! chosen at run time) that shows the swarm moving in the plane, its trails, the
//! nominal and target formations, the edges flashing as samples cross them, and per
//! agent its events, rate, the paper's count and liveness. `replay` serves the same
//! page from a finished run's `trace.csv` (`replay`).
//!
//! `server.rs` is the HTTP side (axum, server-sent events), `live.rs` the Zenoh side
//! (it only subscribes), `state.rs` and `layout.rs` the plain data in between.

pub mod layout;
pub mod live;
pub mod replay;
pub mod server;
pub mod state;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use anyhow::{bail, Context, Result};
use design::config::Swarm;

use live::{Follow, Listeners, Live};
use server::Server;

/// `--web` and `--web-linger`, shared by `run` and `monitor`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct WebFlags {
    /// Serve a live view of the swarm in a browser on this address (`--web` alone:
    /// 127.0.0.1 on a port chosen at run time; `--web=127.0.0.1:8080` to choose, the
    /// `=` is needed). The URL is printed (not by `run --quiet`); `run` also writes it to run.json (`web`),
    /// `monitor` reads the scenario file from the run.json of the swarm it attaches
    /// to. It only listens to the run's traffic.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, require_equals = true,
          default_missing_value = "127.0.0.1:0")]
    pub web: Option<String>,
    /// How long the live view stays up with the final state after the run ends, in
    /// seconds (Ctrl-C ends it sooner). Default: until Ctrl-C when standard output
    /// is a terminal, 0 otherwise.
    #[arg(long, value_name = "SECS", requires = "web")]
    pub web_linger: Option<f64>,
}

impl WebFlags {
    /// The linger, checked: `None` is "until Ctrl-C".
    fn linger(&self) -> Result<Option<Duration>> {
        match self.web_linger {
            Some(s) if s.is_finite() && s >= 0.0 => Ok(Some(Duration::from_secs_f64(s))),
            Some(s) => bail!("--web-linger must be a number of seconds ≥ 0, not {s}"),
            None if std::io::stdout().is_terminal() => Ok(None),
            None => Ok(Some(Duration::ZERO)),
        }
    }
}

/// A live view attached to a session.
pub struct LiveWeb {
    pub url: String,
    live: Arc<Mutex<Live>>,
    server: Arc<Server>,
    refresh: tokio::task::JoinHandle<()>,
    _listeners: Listeners,
    linger: Option<Duration>,
    /// Print nothing (`run --quiet`).
    quiet: bool,
}

impl LiveWeb {
    /// Binds the server and subscribes to the plans of `follow` on `session`.
    pub async fn start(
        flags: &WebFlags,
        session: &zenoh::Session,
        follow: Follow,
    ) -> Result<LiveWeb> {
        let linger = flags.linger()?;
        let addr = server::parse_addr(flags.web.as_deref().unwrap_or("127.0.0.1:0"))?;
        let server = Arc::new(Server::bind(addr).await?);
        let live = Arc::new(Mutex::new(Live::new(follow)));
        let listeners = live::listen(session, &live).await?;
        let refresh = tokio::spawn(live::refresh_loop(Arc::clone(&live), Arc::clone(&server)));
        Ok(LiveWeb {
            url: server.url.clone(),
            live,
            server,
            refresh,
            _listeners: listeners,
            linger,
            quiet: false,
        })
    }

    /// `run --web`: the view of the command's plans, on the coordinator's own session.
    pub async fn for_run(
        flags: &WebFlags,
        prepared: &crate::engine::Prepared,
        config: &Path,
        session: &zenoh::Session,
    ) -> Result<Option<LiveWeb>> {
        if flags.web.is_none() {
            return Ok(None);
        }
        let follow = Follow {
            swarm: Arc::new(prepared.swarm.clone()),
            plans: prepared.plans.clone(),
            base_run_id: prepared.base_run_id.clone(),
            mode: prepared.mode_name().to_owned(),
            config: config.display().to_string(),
            out: prepared.out.clone(),
        };
        let mut web = LiveWeb::start(flags, session, follow).await?;
        web.quiet = prepared.quiet;
        if !prepared.quiet {
            eprintln!("coordinator: live view at {}", web.url);
        }
        Ok(Some(web))
    }

    /// The command is over (`failure`: why not, if it failed): the page shows it, and
    /// stays for the linger (or until Ctrl-C) with the final state.
    /// `signals` is the command's one listener, so a Ctrl-C already sent counts.
    pub async fn end(self, failure: Option<String>, signals: &mut crate::process::Signals) {
        let interrupted = failure
            .as_deref()
            .is_some_and(|f| f.starts_with("interrupted by"));
        {
            let mut l = self.live.lock().unwrap_or_else(|e| e.into_inner());
            l.state
                .finish(failure.map(|f| format!("the run failed: {f}")));
        }
        // Let the last frame (and a report written at the end) reach the pages.
        tokio::time::sleep(Duration::from_millis(300)).await;
        if interrupted {
            return;
        }
        match self.linger {
            Some(d) if d.is_zero() => {}
            Some(d) => {
                if !self.quiet {
                    eprintln!(
                        "coordinator: the live view stays at {} for {} s (Ctrl-C to end)",
                        self.url,
                        d.as_secs_f64()
                    );
                }
                tokio::select! {
                    _ = tokio::time::sleep(d) => {}
                    _ = signals.recv() => {}
                }
            }
            None => {
                if !self.quiet {
                    eprintln!(
                        "coordinator: the live view stays at {} until Ctrl-C",
                        self.url
                    );
                }
                signals.recv().await;
            }
        }
        self.refresh.abort();
        drop(self.server);
    }
}

/// `monitor --web`: attaches to the swarm of the newest live `run.json` under `out`
/// (or of `--run`), loads its scenario from run.json's `config`, and serves the view
/// until its last plan ends (then the linger) or Ctrl-C.
pub async fn monitor_web(attach: &crate::monitor::Attach, flags: &WebFlags) -> Result<()> {
    let (path, info) = find_run_json(&attach.out, attach.run.as_deref())?;
    let field = |k: &str| -> Result<String> {
        info[k]
            .as_str()
            .map(str::to_owned)
            .with_context(|| format!("{}: no {k:?}", path.display()))
    };
    let endpoint = match &attach.connect {
        Some(e) => e.clone(),
        None => field("endpoint")?,
    };
    let config = PathBuf::from(field("config")?);
    let swarm = Swarm::load(&config)
        .with_context(|| format!("loading the run's scenario {}", config.display()))?;
    let names: Vec<String> = info["plans"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(str::to_owned))
                .collect()
        })
        .unwrap_or_default();
    if names.is_empty() {
        bail!("{}: no plans", path.display());
    }
    let plans = names
        .iter()
        .map(|n| layout::plan_named(&swarm, n))
        .collect::<Result<Vec<_>>>()?;
    let follow = Follow {
        swarm: Arc::new(swarm),
        plans,
        base_run_id: field("base_run_id")?,
        mode: field("mode")?,
        config: config.display().to_string(),
        out: path.parent().map(Path::to_path_buf).unwrap_or_default(),
    };
    let session = attach.open(&endpoint).await?;
    let web = LiveWeb::start(flags, &session, follow).await?;
    println!("monitor: live view at {}", web.url);
    let mut signals = crate::process::Signals::new();
    let pid = info["pid"].as_u64().unwrap_or(0);
    loop {
        tokio::select! {
            _ = signals.recv() => {
                let _ = session.close().await;
                return Ok(());
            }
            _ = tokio::time::sleep(Duration::from_millis(200)) => {}
        }
        let done = web
            .live
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .all_done();
        let gone = pid > 0 && !Path::new(&format!("/proc/{pid}")).exists();
        if done || gone {
            break;
        }
    }
    web.end(None, &mut signals).await;
    let _ = session.close().await;
    Ok(())
}

/// The `run.json` to attach to: the newest one under `out` whose coordinator is alive
/// (of run `run` if given).
fn find_run_json(out: &Path, run: Option<&str>) -> Result<(PathBuf, serde_json::Value)> {
    crate::monitor::discover::newest_live_run(out, |v| {
        run.is_none_or(|r| v["run_id"] == r || v["base_run_id"] == r)
    })
    .with_context(|| {
        format!(
            "monitor --web: no run.json of a live coordinator under {}{} (the view needs \
             its scenario file and plans)",
            out.display(),
            run.map(|r| format!(" for run {r}")).unwrap_or_default()
        )
    })
}
