//! One plan in progress: what every plan of a run shares (`Options`), what the run
//! logic hears from the swarm (`Heard`), and the plan's state (`PlanRun`) with the one
//! place its failures are noticed (`PlanRun::next`).
//!
//! Why apart from `plan.rs`: set-up, the lockstep and real-time pacing, restarts and
//! the results all work on a `PlanRun`, and `plan.rs` calls them in order; this leaf
//! keeps the imports one way.

use std::collections::{BTreeMap, VecDeque};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Result;
use design::config::{Plan, Swarm};
use tokio::time::Instant;
use wire::{FinalStatus, Mode, Status};

use super::control::ControlOut;
use super::failure::RunFailure;
use super::fleet::{Fleet, HostPlan};
use super::inbox::{Event, Inbox};
use super::observe::RunEvent;
use super::router::RunJson;
use super::slices::Bindings;
use crate::process::children::describe;

/// What every plan of a run shares.
#[derive(Debug, Clone)]
pub struct Options {
    pub program: PathBuf,
    pub subcommand: bool,
    /// The scenario file (for `run.json`; the agents never read it).
    pub config: PathBuf,
    pub trace_every: u64,
    pub endpoint: String,
    pub mode: Mode,
    pub speedup: f64,
    pub hang: Duration,
    pub ready_timeout: Duration,
    /// Restarts allowed per agent mid-run (`--restart on-failure`); 0: fail fast.
    pub max_restarts: u32,
    /// Under restarts, how long a host daemon lost mid-run may take to be back
    /// before the run fails naming it (`--host-back-ms`).
    pub host_back: Duration,
    /// No progress bar (and nothing printed but errors).
    pub quiet: bool,
    /// The router's user/password dictionary, if it authenticates its clients.
    pub auth_file: Option<PathBuf>,
    /// TLS files (checked) the local agents connect with.
    pub tls: Option<net::Tls>,
    /// Where each agent runs (`--hosts`); `None`: every agent is a child of this process.
    pub hosts: Option<HostPlan>,
    /// `--tolerance`: the fraction of the formation's diameter it must come within.
    pub tolerance: f64,
    /// `--record`: the recordings' file (one per plan).
    pub record: Option<PathBuf>,
    /// `--plant-cmd`: one external plant process per agent.
    pub plant_cmd: Option<String>,
    /// How long an agent waits for its external plant's measurement.
    pub plants_timeout: Duration,
    /// Real time: carry on through an overload and report it (`pace.rs`), instead
    /// of stopping the run.
    pub allow_overload: bool,
    /// Told what the engine notices and does (see `observe.rs`).
    pub observer: Option<super::observe::Observer>,
}

/// What the run logic hears from the swarm, failures aside.
#[derive(Debug)]
pub enum Heard {
    Status(usize, Status),
    Ready,
    /// The agent's process died mid-run and a replacement was started.
    Restarted(usize),
}

/// A plan in progress.
pub struct PlanRun<'a> {
    pub swarm: &'a Swarm,
    pub plan: &'a Plan,
    pub opts: &'a Options,
    pub inbox: Inbox,
    pub control: ControlOut,
    pub fleet: Fleet,
    /// The session that owns each agent id (bound at its slice query).
    pub bindings: Arc<Bindings>,
    pub ready: Vec<bool>,
    /// Agents whose final status arrived (their exit is expected from then on).
    pub finished: Vec<bool>,
    pub finals: Vec<Option<FinalStatus>>,
    /// Whether the instants are running (restarts happen only then).
    pub running: bool,
    pub restarts: Restarts,
    /// `run.json`, rewritten when an agent is restarted.
    pub run_json: RunJson,
    /// `Stop` went out mid-run (an overload): an agent that exits cleanly or drops
    /// its token now is on its way out, its final status expected, not lost.
    pub stopping: bool,
    /// Why the run was stopped early (the overload's message), if it was.
    pub stopped_for: Option<String>,
    /// Host daemons lost mid-run, waited for (under restarts; `hostloss.rs`).
    pub hosts_down: BTreeMap<String, HostDown>,
    /// What `next` hands out before reading the inbox again.
    pub queued: VecDeque<Heard>,
}

/// A host daemon lost mid-run under restarts: since when, and its agents then
/// unfinished (dead until it is back and they are restarted there).
#[derive(Debug, Clone)]
pub struct HostDown {
    pub since: Instant,
    pub ids: Vec<usize>,
}

impl PlanRun<'_> {
    pub fn pid(&self, id: usize) -> u32 {
        self.fleet.pid(id)
    }

    /// The next status or readiness before `deadline` (`Ok(None)`: it passed); a dead,
    /// lost or failed agent is an error.
    pub async fn next(&mut self, deadline: Instant) -> Result<Option<Heard>, RunFailure> {
        loop {
            if let Some(h) = self.queued.pop_front() {
                return Ok(Some(h));
            }
            // A lost host's deadline ends the wait too (then the run fails).
            self.check_hosts_down()?;
            let until = self.host_deadline().map_or(deadline, |d| d.min(deadline));
            let Some(ev) = self.inbox.next(until).await else {
                if until < deadline {
                    continue;
                }
                return Ok(None);
            };
            if let Some(id) = ev_agent(&ev).filter(|&id| self.on_down_host(id)) {
                // The old processes of a lost host: dead to the run until restarted.
                tracing::debug!("ignored {ev:?} of agent {id}, whose host is down");
                continue;
            }
            match ev {
                Event::Status {
                    id,
                    status: Status::Failed { message },
                } => {
                    return Err(RunFailure::Failed {
                        id,
                        pid: self.pid(id),
                        message,
                    })
                }
                Event::Status { id, status } => return Ok(Some(Heard::Status(id, status))),
                Event::Alive { id, up: true } => {
                    self.ready[id - 1] = true;
                    return Ok(Some(Heard::Ready));
                }
                Event::Alive { id, up: false } if !self.finished[id - 1] => {
                    if self.stopping {
                        continue;
                    }
                    if self.running && self.restarts.max > 0 {
                        // The process's exit follows (then it is restarted), or the
                        // hang timeout catches a live process without a session.
                        tracing::debug!("agent {id}'s liveliness token went away");
                        continue;
                    }
                    return Err(self.explain_loss(id).await);
                }
                Event::Exited { id, status } if self.stopping && status.success() => {
                    tracing::debug!("agent {id} exited after Stop; its final status is expected");
                }
                Event::Exited { id, status } if self.finished[id - 1] && !status.success() => {
                    // Its final status is in: nothing of the run is lost with it.
                    tracing::warn!(
                        "agent {id} (pid {}) {} after its final status",
                        self.pid(id),
                        describe(status)
                    );
                }
                Event::Exited { id, status } if !self.finished[id - 1] => {
                    // Stopping (an overload), a death loses the agent's final status:
                    // a replacement would wait for a `Resume` that never comes.
                    let restartable = self.running && !self.stopping && self.restarts.allowed(id);
                    if restartable {
                        let old_pid = self.pid(id);
                        self.restart(id, &describe(status)).await?;
                        super::observe::emit(&self.opts.observer, || RunEvent::Restarted {
                            id,
                            old_pid,
                            pid: self.pid(id),
                            how: describe(status),
                        });
                        return Ok(Some(Heard::Restarted(id)));
                    }
                    return Err(self.explain_loss(id).await);
                }
                Event::HostLost { host } => {
                    let ids: Vec<usize> = self
                        .fleet
                        .agents_on(&host)
                        .into_iter()
                        .filter(|&id| !self.finished[id - 1])
                        .collect();
                    if ids.is_empty() || self.hosts_down.contains_key(&host) {
                        continue;
                    }
                    if !(self.running && self.restarts.max > 0) || self.stopping {
                        return Err(RunFailure::HostLost { host, ids });
                    }
                    self.host_lost(&host, ids)?;
                }
                Event::HostBack { host } => self.host_back(&host).await?,
                Event::Alive { .. } | Event::Exited { .. } => {}
            }
        }
    }

    /// Why agent `id` vanished: its `Failed` message if one is on its way, else its
    /// exit status once the process is reaped, else a lost session.
    async fn explain_loss(&mut self, id: usize) -> RunFailure {
        let pid = self.pid(id);
        let deadline = Instant::now() + Duration::from_millis(300);
        loop {
            if let Some(status) = self.fleet.exit_status(id) {
                // Give a `Failed` status already in the queue a chance to be read.
                while let Some(ev) = self.inbox.next_within(Duration::from_millis(20)).await {
                    if let Event::Status {
                        id: from,
                        status: Status::Failed { message },
                    } = ev
                    {
                        if from == id {
                            return RunFailure::Failed { id, pid, message };
                        }
                    }
                }
                let mut how = describe(status);
                // An exit with a status is the agent's own error: say what it was.
                if status.code().is_some() {
                    if let Some(line) = self.fleet.last_log_line(id) {
                        how = format!("{how}; its log ends: {line}");
                    }
                }
                return RunFailure::Died { id, pid, how };
            }
            match self.inbox.next(deadline).await {
                Some(Event::Status {
                    id: from,
                    status: Status::Failed { message },
                }) if from == id => return RunFailure::Failed { id, pid, message },
                Some(Event::HostLost { host }) if host == self.fleet.host_of(id) => {
                    let ids = self.fleet.agents_on(&host);
                    return RunFailure::HostLost { host, ids };
                }
                Some(_) => {}
                None => return RunFailure::Lost { id, pid },
            }
        }
    }

    /// Records a final status.
    pub fn take_final(&mut self, id: usize, f: FinalStatus) {
        self.finished[id - 1] = true;
        self.finals[id - 1] = Some(f);
    }

    /// Waits for the final status of every agent.
    pub async fn collect_finals(&mut self, wait: Duration) -> Result<(), RunFailure> {
        let deadline = Instant::now() + wait;
        while self.finished.iter().any(|f| !f) {
            match self.next(deadline).await? {
                Some(Heard::Status(id, Status::Final(f))) => self.take_final(id, *f),
                Some(_) => {}
                None => {
                    let missing: Vec<usize> = (1..=self.swarm.n)
                        .filter(|&id| !self.finished[id - 1])
                        .collect();
                    return Err(RunFailure::Deadline {
                        what: format!(
                            "final status of agents {}",
                            super::failure::id_list(&missing, 10)
                        ),
                        ms: wait.as_millis() as u64,
                    });
                }
            }
        }
        Ok(())
    }
}

/// The agent an event is about, if any.
fn ev_agent(ev: &Event) -> Option<usize> {
    match ev {
        Event::Alive { id, .. } | Event::Exited { id, .. } | Event::Status { id, .. } => Some(*id),
        Event::HostLost { .. } | Event::HostBack { .. } => None,
    }
}

/// Restart bookkeeping of one plan.
#[derive(Debug, Clone)]
pub struct Restarts {
    /// Restarts allowed per agent (0: fail fast, the default).
    pub max: u32,
    /// Restarts so far, per agent (index id − 1).
    pub count: Vec<u32>,
    /// When the current replacement's predecessor was found dead (until resumed).
    pub pending: Vec<Option<Instant>>,
    /// Per agent, from death noticed to `Resume` sent, for each restart.
    pub rejoin: Vec<Vec<Duration>>,
}

impl Restarts {
    pub fn new(n: usize, max: u32) -> Restarts {
        Restarts {
            max,
            count: vec![0; n],
            pending: vec![None; n],
            rejoin: vec![Vec::new(); n],
        }
    }

    /// Whether agent `id` may be restarted once more.
    pub fn allowed(&self, id: usize) -> bool {
        self.count.get(id - 1).is_some_and(|&c| c < self.max)
    }

    pub fn is_pending(&self, id: usize) -> bool {
        self.pending.get(id - 1).is_some_and(Option::is_some)
    }

    pub fn any_pending(&self) -> bool {
        self.pending.iter().any(Option::is_some)
    }
}
