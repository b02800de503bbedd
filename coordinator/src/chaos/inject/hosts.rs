//! The injector's faults on hosts (`--hosts-netns`): a `host` fault SIGKILLs a
//! host daemon and starts it again after its planned downtime, a `link` fault takes
//! the host's veth down for its planned outage and up again. One host is struck at
//! a time (the others keep the swarm going), and only one whose agents are all free
//! (else the fault waits, up to [`POSTPONE_MAX`]; so does an agent's fault while
//! every agent is in one); it keeps them busy while it lasts, and files what the engine saw: the host's token gone
//! (`HostLost`) and back, its agents found hung (a link cut for longer than the
//! hang timeout), restarted and resumed. The fault is over when it is up again and
//! every agent of it that was hung or restarted has resumed.

use std::time::{Duration, Instant};

use rand::Rng;

use super::{FaultKind, HostActions, Injector};
use crate::chaos::record::HostRecord;

/// How long a fault may wait for a free host (or agent).
pub const POSTPONE_MAX: Duration = Duration::from_secs(15);
/// How often it looks again meanwhile.
const RETRY: Duration = Duration::from_millis(250);

impl Injector {
    fn host_index(&self, name: &str) -> Option<usize> {
        self.hosts.names.iter().position(|n| n == name)
    }

    /// The agents of host k (1-based).
    fn agents_of(&self, k: usize) -> Vec<usize> {
        (1..=self.hosts.of_agent.len())
            .filter(|&id| self.hosts.of_agent[id - 1] == k)
            .collect()
    }

    /// When host fault `f`'s planned downtime ends (while it is down).
    pub(super) fn host_deadline(&self, f: usize) -> Option<Instant> {
        let r = &self.faults[f];
        if r.host.as_ref()?.up_s.is_some() {
            return None;
        }
        Some(self.t0? + Duration::from_secs_f64(r.injected_s?) + self.plan[f].down_for?)
    }

    /// When postponed fault `f` is looked at again.
    pub(super) fn retry_at(&self, _f: usize) -> Option<Instant> {
        Some(Instant::now() + RETRY)
    }

    pub(super) fn host_timers(&mut self, now: Instant, h: &mut dyn HostActions) {
        for k in 1..=self.host_busy.len() {
            let Some(f) = self.host_busy[k - 1] else {
                continue;
            };
            if self.host_deadline(f).is_some_and(|d| d <= now) {
                self.bring_up(f, k, now, h);
            }
        }
    }

    /// Fault `f` waits to be struck again (true), unless it waited long enough.
    pub(super) fn postpone(&mut self, f: usize, now: Instant) -> bool {
        let planned = self.t0.map(|t0| t0 + self.plan[f].at);
        if planned.is_some_and(|p| now < p + POSTPONE_MAX) {
            self.postponed.push(f);
            true
        } else {
            false
        }
    }

    /// Host fault `f` on host k is over: the daemon started again, or the link up.
    fn bring_up(&mut self, f: usize, k: usize, now: Instant, h: &mut dyn HostActions) {
        let s = self.secs(now);
        let kind = self.faults[f].kind;
        let result = match kind {
            FaultKind::Host => h.start_daemon(k).map(Some),
            _ => h.set_link(k, true).map(|()| None),
        };
        let r = &mut self.faults[f];
        let Some(rec) = r.host.as_mut() else { return };
        rec.up_s = Some(s);
        match result {
            Ok(pid) => {
                rec.new_daemon_pid = pid;
                if let Some(pid) = pid {
                    self.seen_pids.insert(pid);
                }
            }
            Err(e) => r.note = Some(format!("bringing host {k} up again: {e}")),
        }
        tracing::info!("chaos: host {k} up again at {s:.3} s");
        self.maybe_over(f, s);
    }

    /// Strikes host fault `f` on a host whose agents are all free.
    pub(super) fn strike_host(&mut self, f: usize, now: Instant, h: &mut dyn HostActions) {
        let s = self.secs(now);
        let one_at_a_time = self.host_busy.iter().all(Option::is_none);
        let free: Vec<usize> = (1..=self.host_busy.len())
            .filter(|_| one_at_a_time)
            .filter(|&k| {
                self.agents_of(k)
                    .iter()
                    .all(|&id| self.busy[id - 1].is_none())
            })
            .collect();
        if free.is_empty() {
            if !self.postpone(f, now) {
                self.faults[f].note = Some(
                    "not injected: another host was struck, or every host had an agent in a \
                     fault"
                        .to_owned(),
                );
            }
            return;
        }
        let k = free[self.rng.gen_range(0..free.len())];
        let agents = self.agents_of(k);
        let kind = self.faults[f].kind;
        let down = self.plan[f].down_for.unwrap_or_default();
        let result = match kind {
            FaultKind::Host => h.kill_daemon(k).map(Some),
            _ => h.set_link(k, false).map(|()| None),
        };
        let name = self.hosts.names[k - 1].clone();
        let r = &mut self.faults[f];
        match result {
            Ok(daemon_pid) => {
                r.injected_s = Some(s);
                r.host = Some(HostRecord {
                    name: name.clone(),
                    agents: agents.clone(),
                    daemon_pid,
                    down_ms: down.as_secs_f64() * 1e3,
                    up_s: None,
                    host_back_s: None,
                    restarted: Vec::new(),
                    restarted_pids: Vec::new(),
                    new_daemon_pid: None,
                });
                self.host_busy[k - 1] = Some(f);
                for id in agents {
                    self.busy[id - 1] = Some(f);
                }
                tracing::info!(
                    "chaos: {} {name} at {s:.3} s for {} ms",
                    kind.name(),
                    down.as_millis()
                );
            }
            Err(e) => r.note = Some(format!("not injected on host {name}: {e}")),
        }
    }

    /// Host fault `f`'s host's token went (`ids`: its agents then unfinished).
    pub(super) fn host_lost(&mut self, host: &str, ids: &[usize], s: f64) {
        let Some(f) = self.host_index(host).and_then(|i| self.host_busy[i]) else {
            // No fault of ours: its agents' restarts are filed as unplanned.
            tracing::warn!("chaos: host {host} lost without a fault");
            return;
        };
        let r = &mut self.faults[f];
        if r.detected_s.is_none() {
            r.detected_s = Some(s);
            r.detected_by = Some("host token gone (liveliness)".to_owned());
        }
        self.open[f].extend(ids.iter().copied());
    }

    pub(super) fn host_back(&mut self, host: &str, s: f64) {
        let Some(f) = self.host_index(host).and_then(|i| self.host_busy[i]) else {
            return;
        };
        if let Some(h) = self.faults[f].host.as_mut() {
            h.host_back_s = Some(s);
        }
    }

    pub(super) fn host_hung(&mut self, f: usize, id: usize, by: &str, s: f64) {
        let r = &mut self.faults[f];
        if r.detected_s.is_none() {
            r.detected_s = Some(s);
            let host = r.host.as_ref().map_or("?", |h| h.name.as_str());
            r.detected_by = Some(format!("{by} (every agent of {host} silent: cut off)"));
        }
        self.open[f].insert(id);
    }

    pub(super) fn host_restarted(&mut self, f: usize, id: usize, pid: u32, how: &str, s: f64) {
        let r = &mut self.faults[f];
        if r.detected_s.is_none() {
            r.detected_s = Some(s);
            r.detected_by = Some(format!("child exit: {how}"));
        }
        if let Some(h) = r.host.as_mut() {
            if !h.restarted.contains(&id) {
                h.restarted.push(id);
                h.restarted.sort_unstable();
            }
            h.restarted_pids.push(pid);
        }
        self.open[f].insert(id);
    }

    pub(super) fn host_resumed(&mut self, f: usize, id: usize, s: f64) {
        self.open[f].remove(&id);
        self.maybe_over(f, s);
    }

    /// Host fault `f` is over once it is up and nothing of it is still open: its
    /// agents are free again.
    fn maybe_over(&mut self, f: usize, s: f64) {
        let up = self.faults[f]
            .host
            .as_ref()
            .is_some_and(|h| h.up_s.is_some());
        if !up || !self.open[f].is_empty() {
            return;
        }
        self.faults[f].back_s = Some(s);
        for b in self.busy.iter_mut().chain(self.host_busy.iter_mut()) {
            if *b == Some(f) {
                *b = None;
            }
        }
    }

    /// At the end: a link still down is brought up (a daemon still down stays so:
    /// the run is over).
    pub(super) fn hosts_finish(&mut self, now: Instant, h: &mut dyn HostActions) {
        for k in 1..=self.host_busy.len() {
            let Some(f) = self.host_busy[k - 1] else {
                continue;
            };
            let down = self.faults[f]
                .host
                .as_ref()
                .is_some_and(|r| r.up_s.is_none());
            if down && self.faults[f].kind == FaultKind::Link {
                self.bring_up(f, k, now, h);
            }
        }
    }
}
