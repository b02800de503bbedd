//! What `monitor` knows of a swarm: per run and agent, the event count, recent
//! arrivals (for the rate over the last second), the last sample's arrival and
//! liveliness. Plain data updated from the subscription callbacks; no I/O.

use std::collections::{BTreeMap, VecDeque};
use std::time::{Duration, Instant};

/// The window of the "rate over the last second".
pub const RATE_WINDOW: Duration = Duration::from_secs(1);

#[derive(Debug, Clone, Default)]
pub struct AgentView {
    /// Events of the agent: the running count carried by its latest sample, so that a
    /// monitor attached mid-run still shows the agent's total.
    pub events: u64,
    /// Samples seen by this monitor (initial broadcasts included).
    pub samples_seen: u64,
    pub arrivals: VecDeque<Instant>,
    pub last_sample: Option<Instant>,
    pub last_instant: u64,
    pub alive: bool,
    /// Its liveliness tokens up (one key per incarnation: a replacement's may come
    /// before its predecessor's goes).
    pub tokens: u32,
}

impl AgentView {
    /// Events per second over the last [`RATE_WINDOW`].
    pub fn rate(&self, now: Instant) -> f64 {
        let n = self
            .arrivals
            .iter()
            .filter(|t| now.duration_since(**t) <= RATE_WINDOW)
            .count();
        n as f64 / RATE_WINDOW.as_secs_f64()
    }
}

#[derive(Debug, Clone, Default)]
pub struct RunView {
    pub agents: BTreeMap<usize, AgentView>,
    pub coordinator_alive: bool,
    pub coordinator_seen: bool,
    pub malformed: u64,
    pub last_activity: Option<Instant>,
}

/// Everything the monitor has seen, by run id.
#[derive(Debug, Clone, Default)]
pub struct MonitorState {
    pub runs: BTreeMap<String, RunView>,
}

impl MonitorState {
    fn run(&mut self, run: &str) -> &mut RunView {
        self.runs.entry(run.to_owned()).or_default()
    }

    pub fn on_sample(
        &mut self,
        run: &str,
        id: usize,
        events: u64,
        instant: u64,
        initial: bool,
        now: Instant,
    ) {
        let r = self.run(run);
        r.last_activity = Some(now);
        let a = r.agents.entry(id).or_default();
        a.samples_seen += 1;
        a.events = a.events.max(events);
        a.last_sample = Some(now);
        a.last_instant = a.last_instant.max(instant);
        if !initial {
            a.arrivals.push_back(now);
        }
        while a
            .arrivals
            .front()
            .is_some_and(|t| now.duration_since(*t) > RATE_WINDOW)
        {
            a.arrivals.pop_front();
        }
    }

    pub fn on_malformed(&mut self, run: &str) {
        self.run(run).malformed += 1;
    }

    pub fn on_agent_alive(&mut self, run: &str, id: usize, alive: bool, now: Instant) {
        let r = self.run(run);
        r.last_activity = Some(now);
        let a = r.agents.entry(id).or_default();
        a.tokens = if alive {
            a.tokens + 1
        } else {
            a.tokens.saturating_sub(1)
        };
        a.alive = a.tokens > 0;
    }

    pub fn on_coordinator_alive(&mut self, run: &str, alive: bool, now: Instant) {
        let r = self.run(run);
        r.last_activity = Some(now);
        r.coordinator_alive = alive;
        r.coordinator_seen |= alive;
    }

    /// The run to show: the one active most recently.
    pub fn current(&self) -> Option<(&String, &RunView)> {
        self.runs
            .iter()
            .filter(|(_, r)| !r.agents.is_empty() || r.coordinator_seen)
            .max_by_key(|(_, r)| r.last_activity)
    }

    /// Whether a coordinator was seen and every coordinator seen has gone.
    pub fn all_done(&self) -> bool {
        self.runs.values().any(|r| r.coordinator_seen)
            && self.runs.values().all(|r| !r.coordinator_alive)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_rates_and_liveness() {
        let mut s = MonitorState::default();
        let t0 = Instant::now();
        s.on_coordinator_alive("r", true, t0);
        s.on_agent_alive("r", 2, true, t0);
        s.on_sample("r", 2, 0, 0, true, t0);
        s.on_sample("r", 2, 1, 5, false, t0);
        s.on_sample("r", 2, 2, 9, false, t0 + Duration::from_millis(500));
        let a = &s.runs["r"].agents[&2];
        assert_eq!((a.events, a.samples_seen, a.last_instant), (2, 3, 9));
        assert_eq!(a.rate(t0 + Duration::from_millis(600)), 2.0);
        assert_eq!(a.rate(t0 + Duration::from_millis(1400)), 1.0);
        assert!(!s.all_done());
        s.on_coordinator_alive("r", false, t0);
        assert!(s.all_done());
        assert_eq!(s.current().unwrap().0, "r");
    }
}
