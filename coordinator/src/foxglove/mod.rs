//! `--foxglove[=ADDR]` on `run` and `monitor`: the swarm live in the Foxglove app.
//! A Foxglove WebSocket server (`foxglove-live`, protocol `foxglove.websocket.v1`)
//! publishes the channels of `channels.rs` — positions, the target formation in
//! force, the graph's edges, the events — from the live view's own Zenoh
//! subscriptions and state (`web::live`), so that it decodes the samples exactly
//! as `--web` does.
//!
//! Why this exists: a second viewer beside the web page, for those who already
//! look at their robots in Foxglove. Like `--web` it only subscribes. The Zenoh
//! callbacks only update the shared state under a short lock; a refresh loop of
//! its own takes a snapshot (≤ 30 frames/s, events as they were heard) and hands
//! it to the server, whose `publish` never waits: a slow client misses frames, the
//! run loses nothing.

pub mod channels;

use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use anyhow::Result;
use foxglove_live::scene::Time;
use foxglove_live::Server;

use crate::web::live::{self, Follow, Listeners, Live};
use channels::Channels;

/// `--foxglove`, shared by `run` and `monitor`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct FoxgloveFlags {
    /// Serve the swarm live to the Foxglove app (Foxglove WebSocket protocol) on this
    /// address (`--foxglove` alone: 127.0.0.1 on a port chosen at run time;
    /// `--foxglove=127.0.0.1:8765` to choose, the `=` is needed). Open the printed
    /// ws:// URL in Foxglove ("Open connection", Foxglove WebSocket). Channels:
    /// /swarm/positions, /swarm/targets, /swarm/edges (foxglove.SceneUpdate, frame
    /// "formation") and /swarm/events (affine_swarm.Event). `run` also writes the URL
    /// to run.json (`foxglove`). It only listens to the run's traffic.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, require_equals = true,
          default_missing_value = "127.0.0.1:0")]
    pub foxglove: Option<String>,
}

/// The fastest frame rate: one frame per this period at most.
const MIN_PERIOD: Duration = Duration::from_millis(33);

/// How often the target formation is sent again though unchanged (for a client
/// that subscribed since).
const TARGETS_EVERY: Duration = Duration::from_secs(1);

/// The frame period for `n` agents: 33 ms (30 frames/s) up to 330 agents, then
/// n/10 ms; never below 10× the time the last frame took, never above 2 s.
pub fn period_for(n: usize, last_build: Duration) -> Duration {
    let base = MIN_PERIOD.max(Duration::from_millis(n as u64 / 10));
    base.max(last_build * 10).min(Duration::from_secs(2))
}

/// A Foxglove server attached to a session.
pub struct LiveFoxglove {
    pub url: String,
    live: Arc<Mutex<Live>>,
    server: Arc<Server>,
    refresh: tokio::task::JoinHandle<()>,
    _listeners: Listeners,
}

fn lock(live: &Mutex<Live>) -> MutexGuard<'_, Live> {
    live.lock().unwrap_or_else(|e| e.into_inner())
}

impl LiveFoxglove {
    /// Binds the server on `addr` (failing with the address named), advertises the
    /// channels and subscribes to the plans of `follow` on `session`.
    pub async fn start(addr: &str, session: &zenoh::Session, follow: Follow) -> Result<Self> {
        // The error's text names the address and its cause already (its source
        // again through anyhow's chain would say the cause twice).
        let server = Arc::new(Server::bind(addr).map_err(|e| anyhow::anyhow!("--foxglove: {e}"))?);
        let channels = Channels::advertise(&server);
        let live = Arc::new(Mutex::new(Live::new(follow).log_events()));
        let listeners = live::listen(session, &live).await?;
        let refresh = tokio::spawn(refresh_loop(
            Arc::clone(&live),
            Arc::clone(&server),
            channels,
        ));
        Ok(LiveFoxglove {
            url: server.url(),
            live,
            server,
            refresh,
            _listeners: listeners,
        })
    }

    /// `run --foxglove`: the plans of the command, on the coordinator's own session.
    pub async fn for_run(
        flags: &FoxgloveFlags,
        prepared: &crate::engine::Prepared,
        config: &Path,
        session: &zenoh::Session,
    ) -> Result<Option<LiveFoxglove>> {
        let Some(addr) = flags.foxglove.as_deref() else {
            return Ok(None);
        };
        let follow = Follow::of_run(prepared, config, session);
        let fox = LiveFoxglove::start(addr, session, follow).await?;
        if !prepared.quiet {
            eprintln!("coordinator: foxglove at {}", fox.url);
        }
        Ok(Some(fox))
    }

    /// Reads whom to trust from `run.json` again, now that the view listens
    /// (`monitor`; see `web::members`).
    pub fn reseed(&self, run_json: &std::path::Path) {
        lock(&self.live).reseed(run_json);
    }

    /// Whether the last plan has run and its coordinator is gone.
    pub fn all_done(&self) -> bool {
        lock(&self.live).all_done()
    }

    /// The command is over (`failure`: why not): the state says so in its next frame.
    pub fn finish(&self, failure: Option<String>) {
        lock(&self.live)
            .state
            .finish(failure.map(|f| format!("the run failed: {f}")));
    }

    /// Lets the last frames out, then closes every connection and stops listening.
    pub async fn end(self) {
        tokio::time::sleep(Duration::from_millis(300)).await;
        self.refresh.abort();
        let stats = self.server.stats();
        tracing::info!("foxglove: done ({stats:?})");
        self.server.shutdown().await;
    }
}

/// What one refresh publishes, taken under the lock and published after it.
struct Snapshot {
    frame: Option<crate::web::state::Frame>,
    layout: Arc<crate::web::layout::Layout>,
    layout_version: u64,
    events: Vec<live::EventSeen>,
}

fn snapshot(live: &Mutex<Live>, period: Duration) -> Snapshot {
    let mut l = lock(live);
    l.poll_report();
    let now = l.now();
    let frame = l.state.changed(now).then(|| {
        l.state
            .frame(now, net::unix_ns(), period.as_millis() as u64)
    });
    let events = l.events.as_mut().map(|log| log.take()).unwrap_or_default();
    Snapshot {
        frame,
        layout: Arc::clone(&l.state.layout),
        layout_version: l.state.layout_version,
        events,
    }
}

/// Publishes `live` on `server` until aborted: positions and edges with every frame,
/// the targets when their segment changes (and every [`TARGETS_EVERY`]), the events
/// as they were heard.
async fn refresh_loop(live: Arc<Mutex<Live>>, server: Arc<Server>, ch: Channels) {
    let n = lock(&live).state.n();
    let mut period = period_for(n, Duration::ZERO);
    // (layout version, segment) of the targets last sent, and when.
    let mut targets: Option<((u64, usize), Instant)> = None;
    loop {
        let snap = snapshot(&live, period);
        let t0 = Instant::now();
        let ns = net::unix_ns();
        let time = Time::from_ns(ns);
        for e in &snap.events {
            server.publish(
                ch.events,
                ns,
                &channels::event_message(&snap.layout, e, time),
            );
        }
        if let Some(frame) = &snap.frame {
            let at = (snap.layout_version, frame.segment);
            let stale =
                targets.is_none_or(|(sent, when)| sent != at || when.elapsed() >= TARGETS_EVERY);
            if stale {
                let msg = channels::targets_message(&snap.layout, frame.segment, time);
                server.publish(ch.targets, ns, &msg);
                targets = Some((at, Instant::now()));
            }
            server.publish(
                ch.positions,
                ns,
                &channels::positions_message(&snap.layout, frame, time),
            );
            server.publish(
                ch.edges,
                ns,
                &channels::edges_message(&snap.layout, frame, time),
            );
            period = period_for(n, t0.elapsed());
        }
        tokio::time::sleep(period).await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periods() {
        assert_eq!(period_for(10, Duration::ZERO), MIN_PERIOD);
        assert_eq!(period_for(1000, Duration::ZERO), Duration::from_millis(100));
        assert_eq!(
            period_for(10, Duration::from_millis(20)),
            Duration::from_millis(200)
        );
    }
}
