//! The live view's listener: Zenoh subscriptions to a run's samples, liveliness and
//! broadcast control (the coordinator's `Start` and `Step`), feeding one
//! [`WebState`], and the loop that turns it into a frame ~10 times a second.
//!
//! It only subscribes: it publishes nothing and declares no token, like `monitor`.
//! A `run` command's plans have the run ids `<base>` (a single plan) or
//! `<base>-<k>` (`run/sequence.rs`); the view follows them in order and starts
//! afresh at each new plan, moving on only at the coordinator's word (its `Members`
//! for the plan, from its session, or `run.json` naming it): a sample or token anyone
//! puts on a later plan's run id never switches the page (`ahead.rs` keeps the
//! tokens until the plan is shown). A sample moves an agent only if it passes the
//! agents' own gate (`members.rs`: from the agent's bound session, newer than the
//! last one).
//! A [`Live`] can also log every event it hears ([`EventLog`], for `--foxglove`'s
//! events channel), bounded between two reads.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Result;
use design::config::{Plan, Swarm};
use wire::keys;
use wire::members::SourceId;
use wire::Control;
use zenoh::sample::SampleKind;

use super::ahead::Ahead;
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

/// Where a run id's traffic stands against the plan a view shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Whose {
    Shown,
    /// A later plan of the command (its index).
    Later(usize),
    /// An earlier plan, or no plan of ours.
    Not,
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
    /// Liveliness of later plans, heard before their coordinator began them.
    ahead: Ahead,
    started: Instant,
    /// A plan's `report.json` to read once its coordinator is gone, until this deadline.
    pending_report: Option<(PathBuf, Instant)>,
}

impl Live {
    /// The view of `follow`'s plans, from the first (or from the plan `run.json`'s
    /// members table is of, for a `monitor` attaching mid-sequence).
    pub fn new(follow: Follow) -> Live {
        let first = follow
            .trust
            .seed
            .as_ref()
            .and_then(|(run, _)| follow.index_of(run))
            .unwrap_or(0);
        let state = WebState::new(
            Arc::clone(&follow.swarm),
            follow.plans[first].clone(),
            follow.layout(first),
        );
        let gate = ViewGate::new(follow.trust.clone(), &follow.run_id(first), follow.swarm.n);
        Live {
            state,
            gate,
            follow,
            current: first,
            ahead: Ahead::default(),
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

    /// Where traffic of run id `run` stands against the plan shown.
    fn whose(&self, run: &str) -> Whose {
        match self.follow.index_of(run) {
            Some(i) if i == self.current => Whose::Shown,
            Some(i) if i > self.current => Whose::Later(i),
            _ => Whose::Not,
        }
    }

    /// Shows later plan `i` from now on, with `gate` (its members so far), and what
    /// was heard of its liveliness while it was ahead.
    fn switch_to(&mut self, i: usize, gate: ViewGate) {
        self.current = i;
        self.pending_report = None;
        let plan = self.follow.plans[i].clone();
        let layout = self.follow.layout(i);
        self.state.switch_plan(plan, layout);
        self.gate = gate;
        if let Some(log) = &mut self.events {
            log.new_plan();
        }
        let heard = self.ahead.take(i);
        match heard.coordinator {
            Some(true) => self.state.on_coordinator_alive(true),
            Some(false) => self.on_coordinator_gone(),
            None => {}
        }
        for (id, up) in heard.agents {
            self.state.on_agent_alive(id, up);
        }
    }

    /// A sample on agent `id`'s key of run `run`, from session `source`: it moves
    /// the agent only if it is of the plan shown and passes the members' gate.
    pub fn on_sample(&mut self, run: &str, id: usize, source: Option<SourceId>, bytes: &[u8]) {
        if self.whose(run) != Whose::Shown {
            return;
        }
        let now = self.now();
        let (d, m) = (
            self.follow.swarm.system.dim(),
            self.follow.swarm.system.inputs(),
        );
        match wire::decode_sample(bytes, d, m) {
            Ok(s) if s.agent as usize == id && self.gate.admit(id, source, &s) => {
                self.state
                    .on_sample(id, s.instant, s.initial, s.events, &s.state, now);
                let known = id <= self.state.n();
                if let (false, true, Some(log)) = (s.initial, known, &mut self.events) {
                    log.push(id, s.instant, s.events);
                }
            }
            _ => self.state.on_rejected(),
        }
    }

    /// A liveliness token `key` went up or down: the plan shown's are applied, a
    /// later plan's kept until it is shown.
    pub fn on_alive(&mut self, key: &str, up: bool) {
        let Some(run) = keys::parse_run(key) else {
            return;
        };
        let whose = self.whose(run);
        let n = self.follow.swarm.n;
        if keys::is_alive_coordinator(key) {
            match whose {
                Whose::Shown if up => self.state.on_coordinator_alive(true),
                Whose::Shown => self.on_coordinator_gone(),
                Whose::Later(i) => self.ahead.coordinator(i, up),
                Whose::Not => {}
            }
        } else if let Some((id, _)) = keys::parse_alive_agent(key) {
            match whose {
                Whose::Shown => self.state.on_agent_alive(id, up),
                Whose::Later(i) => self.ahead.agent(i, id, n, up),
                Whose::Not => {}
            }
        }
    }

    /// A broadcast control message on run `run`'s key from session `source`. Only
    /// the coordinator's counts; the first of a later plan (its `Members`) moves the
    /// view on to that plan.
    pub fn on_control(&mut self, run: &str, source: Option<SourceId>, bytes: &[u8]) {
        let c = match self.whose(run) {
            Whose::Shown => self.gate.control(source, bytes).ok().flatten(),
            Whose::Later(i) => {
                let mut gate = ViewGate::new(self.follow.trust.clone(), run, self.follow.swarm.n);
                match gate.control(source, bytes) {
                    Ok(c) => {
                        self.switch_to(i, gate);
                        c
                    }
                    // Not the coordinator's: the plan shown stays.
                    Err(_) => return,
                }
            }
            Whose::Not => return,
        };
        match c {
            Some(Control::Start {
                start_unix_ns,
                period_ns,
                mode,
                ..
            }) => {
                let period = (mode == wire::Mode::Realtime).then_some(period_ns);
                self.state.on_start(start_unix_ns, period.unwrap_or(0));
            }
            Some(Control::Step { k, .. }) => self.state.on_step(k + 1),
            _ => {}
        }
    }

    /// Reads `run.json` at `path` again for whom to trust (see
    /// [`ViewGate::reseed`]); an unreadable one changes nothing.
    pub fn reseed(&mut self, path: &std::path::Path) {
        let trust = std::fs::read_to_string(path)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| Trust::of_run_json(&v));
        let Some(t) = trust else { return };
        self.follow.trust = t.clone();
        // run.json names a later plan: the coordinator began it (the file is
        // written before each plan's `Members`).
        if let Some(Whose::Later(i)) = t.seed.as_ref().map(|(run, _)| self.whose(run)) {
            let gate = ViewGate::new(t, &self.follow.run_id(i), self.follow.swarm.n);
            self.switch_to(i, gate);
        } else {
            let run = self.follow.run_id(self.current);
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
    let lv = Arc::clone(live);
    let samples = session
        .declare_subscriber(keys::any_run_samples())
        .callback(move |sample| {
            let Some((run, id, _)) = keys::parse_agent_key(sample.key_expr().as_str()) else {
                return;
            };
            let bytes = sample.payload().to_bytes();
            lock(&lv).on_sample(&run, id, net::source_of(&sample), &bytes);
        })
        .await
        .map_err(|e| anyhow::anyhow!("subscribing to samples: {e}"))?;
    let lv = Arc::clone(live);
    let alive = session
        .liveliness()
        .declare_subscriber(keys::any_run_alive())
        .history(true)
        .callback(move |sample| {
            let up = sample.kind() == SampleKind::Put;
            lock(&lv).on_alive(sample.key_expr().as_str(), up);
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
            lock(&lv).on_control(&run, net::source_of(&sample), &bytes);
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
#[path = "live_tests.rs"]
mod tests;
