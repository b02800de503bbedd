//! What the live page knows of a plan in progress: per agent its latest position,
//! events, samples seen, recent arrivals and liveness; the run's phase, instant and
//! errors. Plain data fed by the Zenoh callbacks (or a replayed trace) and turned
//! into one [`Frame`] per refresh, so the page gets a bounded snapshot ~10 times a
//! second however many samples arrive. No I/O and no clock: every call is given the
//! time, in seconds since the server started.

use std::collections::VecDeque;
use std::sync::Arc;

use design::config::{Plan, Swarm};
use nalgebra::DVector;
use report::Errors;
use serde::Serialize;

use super::layout::Layout;

/// The window of the "rate over the last second", s.
pub const RATE_WINDOW_S: f64 = 1.0;

/// Where a plan is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Agents starting, nothing running yet.
    Waiting,
    Running,
    Finished,
}

#[derive(Debug, Clone, Default)]
struct AgentLive {
    /// The latest state (broadcast sample, or the trace's true state), full length d.
    state: Option<Vec<f64>>,
    /// The agent's event count (the running count its latest sample carries).
    events: u64,
    /// Samples (or trace events) seen: the page flashes an agent's edges when it grows.
    samples: u64,
    arrivals: VecDeque<f64>,
    last_instant: u64,
    alive: bool,
    /// Its liveliness tokens up (one key per incarnation: a replacement's may come
    /// before its predecessor's goes).
    tokens: u32,
}

/// One refresh of the page: columns, one entry per agent (index id − 1).
#[derive(Debug, Clone, Serialize)]
pub struct Frame {
    pub seq: u64,
    pub phase: Phase,
    /// Instants elapsed (the latest instant known to have run).
    pub instant: u64,
    pub steps: usize,
    /// The segment (target formation) in force.
    pub segment: usize,
    /// Errors of the positions shown against the targets in force (null until every
    /// agent has one).
    pub errors: Option<ErrorsView>,
    /// The final errors of the true states, from `report.json`, once written.
    pub final_errors: Option<ErrorsView>,
    /// The report's event counts, once written.
    pub report_events: Option<Vec<u64>>,
    pub coordinator: bool,
    pub rejected: u64,
    pub notes: Vec<String>,
    /// The server's refresh period, ms (it grows when a frame is slow to build).
    pub period_ms: u64,
    /// When the frame was built, ms since the Unix epoch (staleness at the client).
    pub built_unix_ms: u64,
    pub x: Vec<Option<f64>>,
    pub y: Vec<Option<f64>>,
    pub events: Vec<u64>,
    pub samples: Vec<u64>,
    pub rate: Vec<f64>,
    pub alive: Vec<bool>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorsView {
    pub leader: f64,
    pub follower: f64,
}

impl From<Errors> for ErrorsView {
    fn from(e: Errors) -> ErrorsView {
        ErrorsView {
            leader: e.leader,
            follower: e.follower,
        }
    }
}

/// The real-time clock of a plan, from the coordinator's `Start`.
#[derive(Debug, Clone, Copy)]
struct Clock {
    start_unix_ns: u64,
    period_ns: u64,
}

/// Everything the page shows of the current plan.
#[derive(Debug, Clone)]
pub struct WebState {
    swarm: Arc<Swarm>,
    plan: Plan,
    pub layout: Arc<Layout>,
    /// Bumped whenever `layout` changes (a new plan).
    pub layout_version: u64,
    agents: Vec<AgentLive>,
    pub phase: Phase,
    instant: u64,
    clock: Option<Clock>,
    coordinator: bool,
    rejected: u64,
    notes: Vec<String>,
    final_errors: Option<ErrorsView>,
    report_events: Option<Vec<u64>>,
    seq: u64,
    /// Something changed since the last frame.
    dirty: bool,
    /// When the plan was seen to end (frames go on a little while the rates decay).
    finished_at: Option<f64>,
}

impl WebState {
    pub fn new(swarm: Arc<Swarm>, plan: Plan, layout: Layout) -> WebState {
        let n = swarm.n;
        WebState {
            swarm,
            plan,
            layout: Arc::new(layout),
            layout_version: 1,
            agents: vec![AgentLive::default(); n],
            phase: Phase::Waiting,
            instant: 0,
            clock: None,
            coordinator: false,
            rejected: 0,
            notes: Vec::new(),
            final_errors: None,
            report_events: None,
            seq: 0,
            dirty: true,
            finished_at: None,
        }
    }

    /// The next plan of the run: everything live starts again.
    pub fn switch_plan(&mut self, plan: Plan, layout: Layout) {
        let version = self.layout_version + 1;
        let notes = std::mem::take(&mut self.notes);
        let seq = self.seq;
        *self = WebState::new(Arc::clone(&self.swarm), plan, layout);
        self.layout_version = version;
        self.notes = notes;
        self.seq = seq;
    }

    pub fn n(&self) -> usize {
        self.agents.len()
    }

    /// A sample of agent `id` (1-based) carrying its running event count, heard at
    /// `now` s. A sample of an unknown agent, of the wrong length, or with fewer events
    /// than one already seen (a replay, out of order) is counted as rejected.
    pub fn on_sample(
        &mut self,
        id: usize,
        instant: u64,
        initial: bool,
        events: u64,
        state: &[f64],
        now: f64,
    ) {
        let d = self.layout.dim;
        let Some(a) = id.checked_sub(1).and_then(|i| self.agents.get_mut(i)) else {
            self.rejected += 1;
            return;
        };
        if state.len() != d || events < a.events || (instant < a.last_instant && !initial) {
            self.rejected += 1;
            return;
        }
        a.state = Some(state.to_vec());
        a.events = events;
        a.samples += 1;
        a.last_instant = a.last_instant.max(instant);
        if !initial {
            a.arrivals.push_back(now);
            if self.phase == Phase::Waiting {
                self.phase = Phase::Running;
            }
        }
        while a.arrivals.front().is_some_and(|t| now - *t > RATE_WINDOW_S) {
            a.arrivals.pop_front();
        }
        self.instant = self.instant.max(instant);
        self.dirty = true;
    }

    /// A replayed trace row of agent `id`: its true state at instant `k` and its
    /// events so far; `new_events` > 0 counts as a sample (its edges flash).
    pub fn on_trace_row(&mut self, id: usize, k: u64, events: u64, state: &[f64], now: f64) {
        let Some(a) = id.checked_sub(1).and_then(|i| self.agents.get_mut(i)) else {
            return;
        };
        let new_events = events.saturating_sub(a.events);
        a.state = Some(state.to_vec());
        a.events = events;
        a.alive = true;
        a.last_instant = k;
        if new_events > 0 {
            a.samples += 1;
            for _ in 0..new_events.min(16) {
                a.arrivals.push_back(now);
            }
        }
        while a.arrivals.front().is_some_and(|t| now - *t > RATE_WINDOW_S) {
            a.arrivals.pop_front();
        }
        self.instant = self.instant.max(k);
        self.phase = Phase::Running;
        self.dirty = true;
    }

    /// One of agent `id`'s tokens went up or down: it is alive while any is up.
    pub fn on_agent_alive(&mut self, id: usize, alive: bool) {
        if let Some(a) = id.checked_sub(1).and_then(|i| self.agents.get_mut(i)) {
            a.tokens = if alive {
                a.tokens + 1
            } else {
                a.tokens.saturating_sub(1)
            };
            a.alive = a.tokens > 0;
            self.dirty = true;
        }
    }

    pub fn on_coordinator_alive(&mut self, alive: bool) {
        self.coordinator = alive;
        if !alive && self.phase != Phase::Waiting {
            self.phase = Phase::Finished;
        }
        self.dirty = true;
    }

    /// The coordinator's `Start` (real time): instant k is due at start + k·period.
    pub fn on_start(&mut self, start_unix_ns: u64, period_ns: u64) {
        if period_ns > 0 {
            self.clock = Some(Clock {
                start_unix_ns,
                period_ns,
            });
        }
        self.phase = Phase::Running;
        self.dirty = true;
    }

    /// The coordinator's lockstep `Step`: instant `k` is decided.
    pub fn on_step(&mut self, k: u64) {
        self.instant = self.instant.max(k);
        self.phase = Phase::Running;
        self.dirty = true;
    }

    pub fn on_rejected(&mut self) {
        self.rejected += 1;
        self.dirty = true;
    }

    /// The plan (or the whole command) ended; `note` says how, if it failed.
    pub fn finish(&mut self, note: Option<String>) {
        self.phase = Phase::Finished;
        self.coordinator = false;
        if let Some(n) = note {
            self.note(n);
        }
        self.dirty = true;
    }

    pub fn note(&mut self, note: String) {
        if self.notes.len() < 20 {
            self.notes.push(note);
        }
        self.dirty = true;
    }

    /// The report of the plan: its final errors and counts, shown beside the live ones.
    pub fn set_report(&mut self, report: &report::Report) {
        self.final_errors = Some(ErrorsView {
            leader: report.final_leader_error,
            follower: report.final_follower_error,
        });
        self.report_events = Some(report.agents.iter().map(|a| a.events).collect());
        self.instant = self.plan.steps as u64;
        self.phase = Phase::Finished;
        self.dirty = true;
    }

    /// Whether a frame built at `now` would show something new: the clock and the
    /// rates move on their own while running, and for [`RATE_WINDOW_S`] after the end.
    pub fn changed(&mut self, now: f64) -> bool {
        if self.phase != Phase::Finished {
            self.finished_at = None;
        } else if self.finished_at.is_none() {
            self.finished_at = Some(now);
        }
        let decaying = self
            .finished_at
            .is_some_and(|t| now - t <= RATE_WINDOW_S + 0.2);
        self.dirty || self.phase == Phase::Running || decaying
    }

    fn elapsed_instant(&self, now_unix_ns: u64) -> u64 {
        let by_clock = self.clock.map_or(0, |c| {
            now_unix_ns.saturating_sub(c.start_unix_ns) / c.period_ns
        });
        let k = if self.phase == Phase::Running {
            self.instant.max(by_clock)
        } else {
            self.instant
        };
        k.min(self.plan.steps as u64)
    }

    /// The errors of the positions shown, if every agent has one.
    fn errors(&self, segment: usize) -> Option<ErrorsView> {
        let seg = self.plan.segments.get(segment)?;
        let p: Option<Vec<DVector<f64>>> = self
            .agents
            .iter()
            .map(|a| a.state.as_deref().map(DVector::from_column_slice))
            .collect();
        let targets = &self.swarm.scenarios.get(seg.scenario)?.targets;
        Some(Errors::of(&self.swarm, &p?, targets).into())
    }

    /// The snapshot the page gets now.
    pub fn frame(&mut self, now: f64, now_unix_ns: u64, period_ms: u64) -> Frame {
        self.seq += 1;
        self.dirty = false;
        let instant = self.elapsed_instant(now_unix_ns);
        let segment = self.layout.segment_at(instant);
        let axes = self.layout.axes;
        let round = |v: f64| (v * 1e4).round() / 1e4;
        let pos: Vec<Option<[f64; 2]>> = self
            .agents
            .iter()
            .map(|a| a.state.as_deref().and_then(|s| axes.project(s)))
            .collect();
        let rate = |a: &AgentLive| {
            a.arrivals
                .iter()
                .filter(|t| now - **t <= RATE_WINDOW_S)
                .count() as f64
                / RATE_WINDOW_S
        };
        Frame {
            seq: self.seq,
            phase: self.phase,
            instant,
            steps: self.plan.steps,
            segment,
            errors: self.errors(segment),
            final_errors: self.final_errors,
            report_events: self.report_events.clone(),
            coordinator: self.coordinator,
            rejected: self.rejected,
            notes: self.notes.clone(),
            period_ms,
            built_unix_ms: now_unix_ns / 1_000_000,
            x: pos.iter().map(|p| p.map(|p| round(p[0]))).collect(),
            y: pos.iter().map(|p| p.map(|p| round(p[1]))).collect(),
            events: self.agents.iter().map(|a| a.events).collect(),
            samples: self.agents.iter().map(|a| a.samples).collect(),
            rate: self.agents.iter().map(rate).collect(),
            alive: self.agents.iter().map(|a| a.alive).collect(),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::super::layout::{plan_named, LayoutInfo};
    use super::*;

    /// Case 1's page state at `scenario`, for the tests of this view and of the
    /// Foxglove channels built from it.
    pub(crate) fn state(scenario: &str) -> WebState {
        let path = format!("{}/../configs/case1-state.toml", env!("CARGO_MANIFEST_DIR"));
        let swarm = Arc::new(Swarm::load(std::path::Path::new(&path)).unwrap());
        let plan = plan_named(&swarm, scenario).unwrap();
        let plans = vec![plan.name.clone()];
        let layout = Layout::of(
            &swarm,
            &plan,
            &LayoutInfo {
                run: "r",
                config: "c",
                mode: "realtime",
                plan_index: 0,
                plans: &plans,
                positions: "samples",
            },
        );
        WebState::new(swarm, plan, layout)
    }

    #[test]
    fn counts_rates_positions_and_flashes() {
        let mut s = state("nominal");
        s.on_agent_alive(3, true);
        s.on_sample(3, 0, true, 0, &[1.0, 2.0, 3.0], 0.0);
        let f = s.frame(0.0, 0, 100);
        assert_eq!(f.phase, Phase::Waiting);
        assert_eq!((f.x[2], f.y[2]), (Some(1.0), Some(2.0)));
        assert_eq!((f.events[2], f.samples[2], f.alive[2]), (0, 1, true));
        assert_eq!(f.x[0], None);
        assert!(f.errors.is_none(), "not every agent has a position");
        s.on_sample(3, 5, false, 1, &[1.5, 2.0, 3.0], 0.2);
        s.on_sample(3, 9, false, 2, &[1.75, 2.0, 3.0], 0.9);
        let f = s.frame(1.0, 0, 100);
        assert_eq!(f.phase, Phase::Running);
        assert_eq!((f.events[2], f.samples[2], f.instant), (2, 3, 9));
        assert_eq!(f.rate[2], 2.0);
        assert_eq!(s.frame(1.5, 0, 100).rate[2], 1.0);
        // A stale sample (fewer events) and a foreign id are rejected, not counted.
        s.on_sample(3, 12, false, 1, &[9.0, 9.0, 9.0], 1.6);
        s.on_sample(11, 12, false, 1, &[9.0, 9.0, 9.0], 1.6);
        s.on_sample(2, 12, false, 1, &[9.0, 9.0], 1.6);
        let f = s.frame(1.6, 0, 100);
        assert_eq!((f.events[2], f.x[2], f.rejected), (2, Some(1.75), 3));
        assert_eq!(f.seq, 4);
    }

    #[test]
    fn errors_once_every_agent_is_placed_and_the_phase_ends() {
        let mut s = state("nominal");
        let nominal: Vec<Vec<f64>> = (0..s.n())
            .map(|i| s.swarm.nominal.row(i).iter().copied().collect())
            .collect();
        for (i, p) in nominal.iter().enumerate() {
            s.on_sample(i + 1, 0, true, 0, p, 0.0);
        }
        let e = s.frame(0.0, 0, 100).errors.expect("errors");
        assert!(e.leader < 1e-12 && e.follower < 1e-12, "{e:?}");
        s.on_coordinator_alive(true);
        s.on_step(40);
        s.on_coordinator_alive(false);
        let f = s.frame(0.1, 0, 100);
        assert_eq!(
            (f.phase, f.instant, f.coordinator),
            (Phase::Finished, 40, false)
        );
        // Frames go on while the rates decay, then stop until something changes.
        assert!(s.changed(0.2));
        assert!(!s.changed(2.0));
        s.note("agent 5 died".into());
        assert!(s.changed(2.1));
    }

    #[test]
    fn the_real_time_clock_gives_the_instant_and_a_maneuver_its_segment() {
        let mut s = state("nominal,rotation");
        s.on_start(1_000_000_000, 10_000_000);
        // 1.5 s after the start at 10 ms per instant: instant 150.
        assert_eq!(s.frame(0.0, 2_500_000_000, 100).instant, 150);
        let second = s.layout.segments[1].start_step as u64;
        s.on_step(second + 3);
        assert_eq!(s.frame(0.0, 0, 100).segment, 1);
        // Never past the plan's end.
        assert_eq!(s.frame(0.0, u64::MAX, 100).instant, s.plan.steps as u64);
        let (plan, layout) = (s.plan.clone(), (*s.layout).clone());
        s.switch_plan(plan, layout);
        assert_eq!((s.layout_version, s.phase), (2, Phase::Waiting));
    }

    #[test]
    fn trace_rows_count_events_and_flash() {
        let mut s = state("nominal");
        s.on_trace_row(1, 0, 0, &[0.0, 0.0, 0.0], 0.0);
        s.on_trace_row(1, 10, 2, &[1.0, 0.0, 0.0], 0.1);
        s.on_trace_row(1, 11, 2, &[1.1, 0.0, 0.0], 0.2);
        let f = s.frame(0.2, 0, 100);
        assert_eq!((f.events[0], f.samples[0], f.rate[0]), (2, 1, 2.0));
        assert_eq!((f.x[0], f.instant), (Some(1.1), 11));
        let r: report::Report = serde_json::from_value(serde_json::json!({
            "scenario": "nominal", "mode": "realtime", "scheme": "state", "dt": 0.01,
            "steps": 1, "duration_s": 0.01, "final_leader_error": 0.5,
            "final_follower_error": 0.25, "final_stress_error": 0.0, "agents": [],
            "initial_error": {"leader": 0.0, "follower": 0.0, "stress": 0.0}, "wall_s": 0.0
        }))
        .unwrap();
        s.set_report(&r);
        let f = s.frame(0.3, 0, 100);
        assert_eq!(f.final_errors.map(|e| e.follower), Some(0.25));
        assert_eq!(f.phase, Phase::Finished);
    }
}
