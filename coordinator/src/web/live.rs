//! The live view's listener: Zenoh subscriptions to a run's samples, liveliness and
//! broadcast control (the coordinator's `Start` and `Step`), feeding one
//! [`WebState`], and the loop that turns it into a frame ~10 times a second.
//!
//! It only subscribes: it publishes nothing and declares no token, like `monitor`.
//! A `run` command's plans have the run ids `<base>` (a single plan) or
//! `<base>-<k>` (`run/sequence.rs`); the view follows them in order and starts
//! afresh at each new plan. A sample moves an agent only if it passes the agents'
//! own gate (`members.rs`: from the agent's bound session, newer than the last one).
//! A [`Live`] can also log every event it hears ([`EventLog`], for `--foxglove`'s
//! events channel), bounded between two reads.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Result;
use design::config::{Plan, Swarm};
use wire::keys;
use wire::Control;
use zenoh::sample::SampleKind;

pub use super::events::{EventLog, EventSeen};
use super::layout::{Layout, LayoutInfo};
use super::members::{Trust, ViewGate};
use super::server::{Published, Server};
use super::state::WebState;

/// The plans of one `run` command, as the view follows them.
#[derive(Clone)]
pub struct Follow {
    pub swarm: Arc<Swarm>,
    pub plans: Vec<Plan>,
    pub base_run_id: String,
    pub mode: String,
    pub config: String,
    /// Where each plan's `report.json` appears (`<out>/<plan name>/`).
    pub out: PathBuf,
    /// Whose control and samples the view takes.
    pub trust: Trust,
}

impl Follow {
    /// The plans of a prepared `run` command (scenario file `config`), followed on
    /// the coordinator's own `session`.
    pub fn of_run(
        prepared: &crate::engine::Prepared,
        config: &std::path::Path,
        session: &zenoh::Session,
    ) -> Follow {
        Follow {
            swarm: Arc::new(prepared.swarm.clone()),
            plans: prepared.plans.clone(),
            base_run_id: prepared.base_run_id.clone(),
            mode: prepared.mode_name().to_owned(),
            config: config.display().to_string(),
            out: prepared.out.clone(),
            trust: Trust::coordinator(net::session_source(session)),
        }
    }

    fn names(&self) -> Vec<String> {
        self.plans.iter().map(|p| p.name.clone()).collect()
    }

    /// The run id of plan `idx` (the rule of `run/sequence.rs`).
    pub fn run_id(&self, idx: usize) -> String {
        if self.plans.len() == 1 {
            self.base_run_id.clone()
        } else {
            format!("{}-{}", self.base_run_id, idx + 1)
        }
    }

    /// Which plan a run id belongs to, if it is one of ours.
    pub fn index_of(&self, run: &str) -> Option<usize> {
        if self.plans.len() == 1 {
            return (run == self.base_run_id).then_some(0);
        }
        let k: usize = run
            .strip_prefix(self.base_run_id.as_str())?
            .strip_prefix('-')?
            .parse()
            .ok()?;
        (1..=self.plans.len()).contains(&k).then(|| k - 1)
    }

    pub fn layout(&self, idx: usize) -> Layout {
        Layout::of(
            &self.swarm,
            &self.plans[idx],
            &LayoutInfo {
                run: &self.run_id(idx),
                config: &self.config,
                mode: &self.mode,
                plan_index: idx,
                plans: &self.names(),
                positions: "the samples on the wire (p̂ᵢ, or ẑᵢ in the output-based \
                            scheme), as each agent last broadcast them",
            },
        )
    }
}

/// The view's state and where it is in the run's plans.
pub struct Live {
    pub state: WebState,
    /// Who may move an agent on the page (the plan shown's members).
    gate: ViewGate,
    /// Every event heard, when someone reads them (`Live::log_events`).
    pub events: Option<EventLog>,
    follow: Follow,
    current: usize,
    started: Instant,
    /// A plan's `report.json` to read once its coordinator is gone, until this deadline.
    pending_report: Option<(PathBuf, Instant)>,
}

impl Live {
    pub fn new(follow: Follow) -> Live {
        let state = WebState::new(
            Arc::clone(&follow.swarm),
            follow.plans[0].clone(),
            follow.layout(0),
        );
        let gate = ViewGate::new(follow.trust.clone(), &follow.run_id(0), follow.swarm.n);
        Live {
            state,
            gate,
            follow,
            current: 0,
            started: Instant::now(),
            pending_report: None,
            events: None,
        }
    }

    /// Keeps an [`EventLog`] of the events heard from now on.
    pub fn log_events(mut self) -> Live {
        self.events = Some(EventLog::default());
        self
    }

    pub fn now(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Whether traffic of `run` is for the plan shown, switching to a later plan.
    fn accept(&mut self, run: &str) -> bool {
        match self.follow.index_of(run) {
            Some(i) if i == self.current => true,
            Some(i) if i > self.current => {
                self.current = i;
                self.pending_report = None;
                let plan = self.follow.plans[i].clone();
                let layout = self.follow.layout(i);
                self.state.switch_plan(plan, layout);
                self.gate
                    .new_plan(&self.follow.run_id(i), self.follow.swarm.n);
                if let Some(log) = &mut self.events {
                    log.new_plan();
                }
                true
            }
            _ => false,
        }
    }

    /// Reads `run.json` at `path` again for whom to trust (see
    /// [`ViewGate::reseed`]); an unreadable one changes nothing.
    pub fn reseed(&mut self, path: &std::path::Path) {
        let trust = std::fs::read_to_string(path)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| Trust::of_run_json(&v));
        if let Some(t) = trust {
            let run = self.follow.run_id(self.current);
            self.follow.trust = t.clone();
            self.gate.reseed(t, &run);
        }
    }

    /// Whether the last plan has run and its coordinator is gone.
    pub fn all_done(&self) -> bool {
        self.current + 1 == self.follow.plans.len()
            && self.state.phase == super::state::Phase::Finished
    }

    fn on_coordinator_gone(&mut self) {
        self.state.on_coordinator_alive(false);
        let dir = self.follow.out.join(&self.follow.plans[self.current].name);
        self.pending_report = Some((
            dir.join("report.json"),
            Instant::now() + Duration::from_secs(3),
        ));
    }

    /// Reads a pending `report.json` (written just before the coordinator's token goes).
    pub fn poll_report(&mut self) {
        let Some((path, deadline)) = &self.pending_report else {
            return;
        };
        let parsed = std::fs::read_to_string(path)
            .ok()
            .and_then(|t| serde_json::from_str::<report::Report>(&t).ok());
        match parsed {
            Some(r) if r.scenario == self.follow.plans[self.current].name => {
                self.state.set_report(&r);
                self.pending_report = None;
            }
            _ if Instant::now() > *deadline => self.pending_report = None,
            _ => {}
        }
    }
}

/// The subscriptions; dropping them stops listening.
pub struct Listeners {
    _samples: zenoh::pubsub::Subscriber<()>,
    _alive: zenoh::pubsub::Subscriber<()>,
    _control: zenoh::pubsub::Subscriber<()>,
}

fn lock(live: &Mutex<Live>) -> std::sync::MutexGuard<'_, Live> {
    live.lock().unwrap_or_else(|e| e.into_inner())
}

/// Subscribes `live` to every run's samples, liveliness and broadcast control on
/// `session` (filtered by run id in the callbacks).
pub async fn listen(session: &zenoh::Session, live: &Arc<Mutex<Live>>) -> Result<Listeners> {
    let (d, m) = {
        let l = lock(live);
        (l.follow.swarm.system.dim(), l.follow.swarm.system.inputs())
    };
    let lv = Arc::clone(live);
    let samples = session
        .declare_subscriber(keys::any_run_samples())
        .callback(move |sample| {
            let key = sample.key_expr().as_str();
            let Some((run, id, _)) = keys::parse_agent_key(key) else {
                return;
            };
            let bytes = sample.payload().to_bytes();
            let source = net::source_of(&sample);
            let mut l = lock(&lv);
            if !l.accept(&run) {
                return;
            }
            let now = l.now();
            match wire::decode_sample(&bytes, d, m) {
                Ok(s) if s.agent as usize == id && l.gate.admit(id, source, &s) => {
                    l.state
                        .on_sample(id, s.instant, s.initial, s.events, &s.state, now);
                    let known = id <= l.state.n();
                    if let (false, true, Some(log)) = (s.initial, known, &mut l.events) {
                        log.push(id, s.instant, s.events);
                    }
                }
                _ => l.state.on_rejected(),
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("subscribing to samples: {e}"))?;
    let lv = Arc::clone(live);
    let alive = session
        .liveliness()
        .declare_subscriber(keys::any_run_alive())
        .history(true)
        .callback(move |sample| {
            let key = sample.key_expr().as_str();
            let up = sample.kind() == SampleKind::Put;
            let Some(run) = keys::parse_run(key) else {
                return;
            };
            let mut l = lock(&lv);
            if !l.accept(run) {
                return;
            }
            if keys::is_alive_coordinator(key) {
                if up {
                    l.state.on_coordinator_alive(true);
                } else {
                    l.on_coordinator_gone();
                }
            } else if let Some(id) = keys::parse_alive_agent(key) {
                l.state.on_agent_alive(id, up);
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("subscribing to liveliness: {e}"))?;
    let lv = Arc::clone(live);
    let control = session
        .declare_subscriber(format!("{}/*/ctl", keys::ROOT))
        .callback(move |sample| {
            let Some(run) = keys::parse_run(sample.key_expr().as_str()).map(str::to_owned) else {
                return;
            };
            let bytes = sample.payload().to_bytes();
            let source = net::source_of(&sample);
            let mut l = lock(&lv);
            if !l.accept(&run) {
                return;
            }
            let Some(c) = l.gate.control(source, &bytes) else {
                return;
            };
            match c {
                Control::Start {
                    start_unix_ns,
                    period_ns,
                    mode,
                    ..
                } => {
                    let period = (mode == wire::Mode::Realtime).then_some(period_ns);
                    l.state.on_start(start_unix_ns, period.unwrap_or(0));
                }
                Control::Step { k, .. } => l.state.on_step(k + 1),
                _ => {}
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("subscribing to control: {e}"))?;
    Ok(Listeners {
        _samples: samples,
        _alive: alive,
        _control: control,
    })
}

/// The refresh period for `n` agents: 100 ms (10 frames/s) up to 300 agents, then
/// n/3 ms (1000 agents: 3 frames/s); never below 10× the time the last frame took.
pub fn period_for(n: usize, last_build: Duration) -> Duration {
    let base = Duration::from_millis(100.max(n as u64 / 3));
    base.max(last_build * 10).min(Duration::from_secs(2))
}

/// Serializes the state's frame (and its layout when it changed) and publishes it.
/// Returns how long that took.
pub fn publish(
    state: &mut WebState,
    now: f64,
    period: Duration,
    layout_cache: &mut (u64, Arc<str>),
    server: &Server,
) -> Duration {
    let t = Instant::now();
    if layout_cache.0 != state.layout_version {
        let text = serde_json::to_string(&*state.layout).unwrap_or_else(|_| "null".into());
        *layout_cache = (state.layout_version, Arc::from(text.as_str()));
    }
    let frame = state.frame(now, net::unix_ns(), period.as_millis() as u64);
    let text = serde_json::to_string(&frame).unwrap_or_else(|_| "null".into());
    server.publish(Published {
        layout_version: layout_cache.0,
        layout: Arc::clone(&layout_cache.1),
        frame: Arc::from(text.as_str()),
    });
    t.elapsed()
}

/// Publishes `live`'s frames on `server` until aborted.
pub async fn refresh_loop(live: Arc<Mutex<Live>>, server: Arc<Server>) {
    let n = lock(&live).state.n();
    let mut cache: (u64, Arc<str>) = (0, Arc::from("null"));
    let mut period = period_for(n, Duration::ZERO);
    loop {
        let built = {
            let mut l = lock(&live);
            l.poll_report();
            let now = l.now();
            if l.state.changed(now) || cache.0 != l.state.layout_version {
                Some(publish(&mut l.state, now, period, &mut cache, &server))
            } else {
                None
            }
        };
        if let Some(b) = built {
            period = period_for(n, b);
        }
        tokio::time::sleep(period).await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn follow(selector: &str) -> Follow {
        let path = format!("{}/../configs/case1-state.toml", env!("CARGO_MANIFEST_DIR"));
        let swarm = Swarm::load(std::path::Path::new(&path)).unwrap();
        let plans = swarm.plans(selector).unwrap();
        Follow {
            swarm: Arc::new(swarm),
            plans,
            base_run_id: "77-ab".into(),
            mode: "lockstep".into(),
            config: path,
            out: PathBuf::from("/nonexistent"),
            trust: Trust::default(),
        }
    }

    #[test]
    fn run_ids_map_to_plans() {
        let one = follow("nominal");
        assert_eq!(one.index_of("77-ab"), Some(0));
        assert_eq!(one.index_of("77-ab-1"), None);
        let all = follow("all");
        assert_eq!(all.index_of("77-ab"), None);
        assert_eq!(all.index_of("77-ab-1"), Some(0));
        assert_eq!(all.index_of("77-ab-6"), Some(5));
        assert_eq!(all.index_of("77-ab-7"), None);
        assert_eq!(all.index_of("77-abc-1"), None);
        assert_eq!(all.run_id(2), "77-ab-3");
    }

    #[test]
    fn a_later_plan_takes_over_and_earlier_traffic_is_ignored() {
        let mut live = Live::new(follow("all"));
        assert!(live.accept("77-ab-1"));
        assert!(live.accept("77-ab-3"));
        assert_eq!(live.state.layout.scenario, "scale-up");
        assert!(!live.accept("77-ab-2"));
        assert!(!live.accept("other"));
        assert!(!live.all_done());
    }

    #[test]
    fn periods() {
        assert_eq!(period_for(10, Duration::ZERO), Duration::from_millis(100));
        assert_eq!(period_for(1000, Duration::ZERO), Duration::from_millis(333));
        assert_eq!(
            period_for(10, Duration::from_millis(30)),
            Duration::from_millis(300)
        );
    }
}
