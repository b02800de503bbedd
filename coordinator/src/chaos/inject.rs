//! The injector: strikes the planned faults at their times on agents drawn from the
//! seed, and files what the engine reports back (restarts, hangs, resumptions)
//! against the fault that caused them — or as unplanned when none did.
//!
//! It is a plain state machine driven by `drive.rs` (an engine event, or its next
//! wake-up time passed), so it never waits and never blocks the run. The faults on
//! hosts (`link`, `host`) are `hosts.rs`'s, acting through [`HostActions`].

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::os;
use super::record::{FaultRecord, Unplanned};
use super::schedule::Planned;
use super::spec::FaultKind;
use crate::engine::RunEvent;

mod hosts;

/// What the injector can do to the run's hosts (`--hosts-netns`): `drive.rs`
/// implements it over the namespaces and the daemons.
pub trait HostActions {
    /// SIGKILLs host k's daemon (1-based); its pid.
    fn kill_daemon(&mut self, k: usize) -> std::io::Result<u32>;
    /// Starts host k's daemon again; its pid.
    fn start_daemon(&mut self, k: usize) -> std::io::Result<u32>;
    /// Takes host k's link down or up.
    fn set_link(&mut self, k: usize, up: bool) -> std::io::Result<()>;
}

/// The run's hosts as the injector sees them: names (host k = `names[k - 1]`) and
/// each agent's host (index id − 1, 1-based host).
#[derive(Debug, Clone, Default)]
pub struct HostMap {
    pub names: Vec<String>,
    pub of_agent: Vec<usize>,
}
/// A hang not detected this long after the hang timeout is given up: the agent is
/// continued and the fault recorded as undetected.
pub const HANG_GIVE_UP: Duration = Duration::from_secs(5);

pub struct Injector {
    plan: Vec<Planned>,
    next: usize,
    rng: ChaCha8Rng,
    hang: Duration,
    /// When the instants started (the engine's `Running`).
    t0: Option<Instant>,
    /// The live pid of every agent (index id − 1).
    pids: Vec<u32>,
    /// Every agent pid the run ever had.
    pub seen_pids: BTreeSet<u32>,
    /// The fault each agent is in (index id − 1).
    busy: Vec<Option<usize>>,
    pub faults: Vec<FaultRecord>,
    pub unplanned: Vec<Unplanned>,
    pub rss_start_kib: Option<u64>,
    /// Where each agent's last incarnation resumed (index id − 1; 0: never
    /// restarted).
    pub resumed_from: Vec<u64>,
    /// The hosts (empty without `--hosts-netns`), the fault each is in, and the
    /// host faults waiting for every agent of their host to be free.
    hosts: HostMap,
    host_busy: Vec<Option<usize>>,
    postponed: Vec<usize>,
    /// Per fault, the agents hung or restarted by it not resumed yet (host faults).
    open: Vec<BTreeSet<usize>>,
}

impl Injector {
    pub fn new(
        plan: Vec<Planned>,
        n: usize,
        hang: Duration,
        seed: u64,
        hosts: HostMap,
    ) -> Injector {
        let faults: Vec<FaultRecord> = plan
            .iter()
            .map(|p| {
                FaultRecord::planned(
                    p.kind,
                    p.at.as_secs_f64(),
                    p.stop_for.map(|d| d.as_secs_f64() * 1e3),
                )
            })
            .collect();
        let open = vec![BTreeSet::new(); faults.len()];
        Injector {
            plan,
            next: 0,
            // Another stream than the schedule's.
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_c4a0_5000_0001),
            hang,
            t0: None,
            pids: vec![0; n],
            seen_pids: BTreeSet::new(),
            busy: vec![None; n],
            faults,
            unplanned: Vec::new(),
            rss_start_kib: None,
            resumed_from: vec![0; n],
            host_busy: vec![None; hosts.names.len()],
            hosts,
            postponed: Vec::new(),
            open,
        }
    }

    /// How many hosts the run has (`--hosts-netns`; 0 without).
    pub fn host_count(&self) -> usize {
        self.hosts.names.len()
    }

    /// When the instants started, and every agent's live pid (index id − 1).
    pub fn live(&self) -> (Option<Instant>, &[u32]) {
        (self.t0, &self.pids)
    }

    fn secs(&self, at: Instant) -> f64 {
        self.t0
            .map_or(0.0, |t0| at.saturating_duration_since(t0).as_secs_f64())
    }

    /// What the engine said, at `at`.
    pub fn on_event(&mut self, ev: RunEvent, at: Instant) {
        let s = self.secs(at);
        match ev {
            RunEvent::Running { pids } => {
                self.t0 = Some(at);
                self.rss_start_kib = os::rss_kib();
                self.seen_pids.extend(pids.iter().copied());
                self.pids = pids;
            }
            RunEvent::Restarted {
                id,
                old_pid,
                pid,
                how,
            } => {
                self.seen_pids.insert(pid);
                if let Some(p) = self.pids.get_mut(id - 1) {
                    *p = pid;
                }
                match self.busy[id - 1] {
                    Some(f) if self.faults[f].host.is_some() => {
                        self.host_restarted(f, id, pid, &how, s)
                    }
                    Some(f) => {
                        let r = &mut self.faults[f];
                        if r.detected_s.is_none() {
                            r.detected_s = Some(s);
                            r.detected_by = Some(format!("child exit: {how}"));
                        }
                        if r.kind == FaultKind::Stop {
                            r.note = Some("a short stop ended in a restart".to_owned());
                        }
                        r.restarted_pid = Some(pid);
                    }
                    None => self.unplanned.push(Unplanned {
                        at_s: s,
                        agent: id,
                        what: format!("pid {old_pid} {how}; restarted as pid {pid}"),
                        back_s: None,
                    }),
                }
            }
            RunEvent::Hung { id, pid, silent } => {
                let by = format!("hang timeout: silent {} ms", silent.as_millis());
                match self.busy[id - 1] {
                    Some(f) if self.faults[f].host.is_some() => self.host_hung(f, id, &by, s),
                    Some(f) => {
                        let r = &mut self.faults[f];
                        if r.detected_s.is_none() {
                            r.detected_s = Some(s);
                            r.detected_by = Some(by);
                        }
                        if r.kind == FaultKind::Stop {
                            r.note = Some("a short stop was taken for a hang".to_owned());
                        }
                    }
                    None => self.unplanned.push(Unplanned {
                        at_s: s,
                        agent: id,
                        what: format!("pid {pid} {by}; killed to be restarted"),
                        back_s: None,
                    }),
                }
            }
            RunEvent::Resumed {
                id, from_instant, ..
            } => {
                if let Some(r) = self.resumed_from.get_mut(id - 1) {
                    *r = from_instant;
                }
                match self.busy[id - 1] {
                    Some(f) if self.faults[f].host.is_some() => self.host_resumed(f, id, s),
                    Some(f) => {
                        self.busy[id - 1] = None;
                        self.faults[f].back_s = Some(s);
                    }
                    None => {
                        if let Some(u) = self
                            .unplanned
                            .iter_mut()
                            .rev()
                            .find(|u| u.agent == id && u.back_s.is_none())
                        {
                            u.back_s = Some(s);
                        }
                    }
                }
            }
            RunEvent::HostLost { host, ids } => self.host_lost(&host, &ids, s),
            RunEvent::HostBack { host, .. } => self.host_back(&host, s),
        }
    }

    /// When the injector next has something to do.
    pub fn next_wake(&self) -> Option<Instant> {
        let t0 = self.t0?;
        let planned = self.plan.get(self.next).map(|p| t0 + p.at);
        let ongoing = self.busy.iter().flatten().filter_map(|&f| self.deadline(f));
        let hosts = self
            .host_busy
            .iter()
            .flatten()
            .filter_map(|&f| self.host_deadline(f));
        let retry = self.postponed.iter().filter_map(|&f| self.retry_at(f));
        planned
            .into_iter()
            .chain(ongoing)
            .chain(hosts)
            .chain(retry)
            .min()
    }

    /// A stopped agent's next moment: a short stop's end, a hang's give-up.
    fn deadline(&self, f: usize) -> Option<Instant> {
        let r = &self.faults[f];
        if r.continued_s.is_some() || r.detected_s.is_some() {
            return None;
        }
        let injected = self.t0? + Duration::from_secs_f64(r.injected_s?);
        match r.kind {
            FaultKind::Stop => Some(injected + self.plan[f].stop_for?),
            FaultKind::Hang => Some(injected + self.hang + HANG_GIVE_UP),
            FaultKind::Kill | FaultKind::Loss | FaultKind::Link | FaultKind::Host => None,
        }
    }

    /// Does what is due at `now` (on the hosts through `hosts`, if the run has any).
    pub fn on_timer(&mut self, now: Instant, mut hosts: Option<&mut dyn HostActions>) {
        let Some(t0) = self.t0 else { return };
        for id in 1..=self.busy.len() {
            let Some(f) = self.busy[id - 1] else { continue };
            if self.faults[f].host.is_none() && self.deadline(f).is_some_and(|d| d <= now) {
                self.cont(f, id, now);
            }
        }
        if let Some(h) = hosts.as_deref_mut() {
            self.host_timers(now, h);
        }
        for f in std::mem::take(&mut self.postponed) {
            match hosts.as_deref_mut() {
                Some(h) if self.faults[f].kind.strikes_a_host() => self.strike_host(f, now, h),
                _ => self.strike(f, now),
            }
        }
        while self.plan.get(self.next).is_some_and(|p| t0 + p.at <= now) {
            let f = self.next;
            self.next += 1;
            if self.faults[f].kind.strikes_a_host() {
                match hosts.as_deref_mut() {
                    Some(h) => self.strike_host(f, now, h),
                    None => {
                        self.faults[f].note = Some("not injected: no hosts".to_owned());
                    }
                }
            } else {
                self.strike(f, now);
            }
        }
    }

    /// SIGCONT for fault `f` on agent `id` (a short stop's end, or a hang nobody
    /// detected).
    fn cont(&mut self, f: usize, id: usize, now: Instant) {
        let s = self.secs(now);
        let pid = self.faults[f].pid.unwrap_or(0);
        let sent = os::signal(pid, libc::SIGCONT);
        let r = &mut self.faults[f];
        r.continued_s = Some(s);
        if let Err(e) = sent {
            r.note = Some(format!("SIGCONT to pid {pid}: {e}"));
        }
        if r.kind == FaultKind::Hang {
            r.note = Some(format!(
                "not detected within the hang timeout + {} s; continued",
                HANG_GIVE_UP.as_secs()
            ));
        }
        r.back_s = Some(s);
        self.busy[id - 1] = None;
    }

    /// Strikes fault `f` on an agent not already in trouble (a loss burst is in the
    /// channel model already: nothing to do).
    fn strike(&mut self, f: usize, now: Instant) {
        if !self.faults[f].kind.strikes_a_process() {
            return;
        }
        let s = self.secs(now);
        let free: Vec<usize> = (1..=self.busy.len())
            .filter(|&id| self.busy[id - 1].is_none())
            .collect();
        if free.is_empty() {
            // Every agent in a fault (a host's): wait a little for one.
            if !self.postpone(f, now) {
                self.faults[f].note = Some("not injected: every agent was in a fault".to_owned());
            }
            return;
        }
        let id = free[self.rng.gen_range(0..free.len())];
        let pid = self.pids[id - 1];
        let sig = match self.faults[f].kind {
            FaultKind::Kill => libc::SIGKILL,
            FaultKind::Stop | FaultKind::Hang => libc::SIGSTOP,
            FaultKind::Loss | FaultKind::Link | FaultKind::Host => return,
        };
        let r = &mut self.faults[f];
        r.agent = Some(id);
        r.pid = Some(pid);
        match os::signal(pid, sig) {
            Ok(()) => {
                r.injected_s = Some(s);
                self.busy[id - 1] = Some(f);
                tracing::info!(
                    "chaos: {} agent {id} (pid {pid}) at {s:.3} s",
                    r.kind.name()
                );
            }
            Err(e) => r.note = Some(format!("not injected: signal to pid {pid}: {e}")),
        }
    }

    /// The run ended early with `err`: a fault in progress on the agent it names was
    /// detected by that failure (the run could not survive it).
    pub fn run_failed(&mut self, err: &str, now: Instant) {
        let s = self.secs(now);
        for id in 1..=self.busy.len() {
            let Some(f) = self.busy[id - 1] else { continue };
            let r = &mut self.faults[f];
            let named = match &r.host {
                Some(h) => format!("host {} ", h.name),
                None => format!("agent {id} (pid {})", r.pid.unwrap_or(0)),
            };
            if r.detected_s.is_none() && err.contains(&named) {
                r.detected_s = Some(s);
                r.detected_by = Some("the run's failure".to_owned());
                r.note = Some(format!("the run could not survive it: {err}"));
            }
        }
    }

    /// At the end: any agent still stopped is continued (so it can be reaped), any
    /// link still down is brought up and any daemon still down started again.
    pub fn finish(&mut self, now: Instant, hosts: Option<&mut dyn HostActions>) {
        if let Some(h) = hosts {
            self.hosts_finish(now, h);
        }
        for id in 1..=self.busy.len() {
            if let Some(f) = self.busy[id - 1] {
                let stopped = matches!(self.faults[f].kind, FaultKind::Stop | FaultKind::Hang);
                if stopped && self.faults[f].continued_s.is_none() {
                    let pid = self.faults[f].pid.unwrap_or(0);
                    let _ = os::signal(pid, libc::SIGCONT);
                    self.faults[f].continued_s = Some(self.secs(now));
                }
            }
        }
    }
}
