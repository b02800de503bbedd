//! The live view: `--web` on `run` and `monitor` serves a page (on 127.0.0.1, port
//! chosen at run time) that shows the swarm moving in the plane, its trails, the
//! nominal and target formations, the edges flashing as samples cross them, and per
//! agent its events, rate, the paper's count and liveness. `replay` serves the same
//! page from a finished run's `trace.csv` (`replay`).
//!
//! `server.rs` is the HTTP side (axum, server-sent events), `live.rs` the Zenoh side
//! (it only subscribes), `state.rs` and `layout.rs` the plain data in between.
//! `monitor --web` attaches through `monitor::views`; `--foxglove` (`crate::foxglove`)
//! publishes the same state to the Foxglove app.

mod ahead;
pub mod events;
pub mod layout;
pub mod live;
pub mod members;
pub mod replay;
pub mod server;
pub mod state;

use std::io::IsTerminal;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use anyhow::{bail, Result};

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
        let follow = Follow::of_run(prepared, config, session);
        let mut web = LiveWeb::start(flags, session, follow).await?;
        web.quiet = prepared.quiet;
        if !prepared.quiet {
            eprintln!("coordinator: live view at {}", web.url);
        }
        Ok(Some(web))
    }

    /// Reads whom to trust from `run.json` again, now that the view listens
    /// (`monitor`; see `members.rs`).
    pub fn reseed(&self, run_json: &Path) {
        self.live
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .reseed(run_json);
    }

    /// Whether the last plan has run and its coordinator is gone.
    pub fn all_done(&self) -> bool {
        self.live
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .all_done()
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
