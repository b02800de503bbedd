//! One plan (a scenario or a maneuver) on a fresh swarm of agent processes: declare
//! the subscribers and the coordinator's liveliness token, spawn the agents, wait for
//! every token, hand the leaders their targets, initialize, run (lockstep or real
//! time), collect every final status, stop the agents and write the results.
//!
//! [`PlanRun::next`] is the one place where the swarm's failures are noticed, in every
//! phase: a child exit, a vanished liveliness token, an agent's `Failed` status.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context, Result};
use design::config::{Plan, Swarm};
use report::Report;
use tokio::sync::mpsc;
use tokio::time::Instant;
use wire::keys::RunKeys;
use wire::{Control, FinalStatus, Mode, Status};

use super::children::{describe, SpawnSpec};
use super::control::ControlOut;
use super::failure::RunFailure;
use super::fleet::{Fleet, HostPlan};
use super::inbox::{Event, Inbox};
use super::router::{write_run_json, RunInfo};
use super::slices::{Bindings, SliceServer};
use super::{lockstep, realtime, results, setup};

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
    pub restarts: super::restart::Restarts,
}

impl PlanRun<'_> {
    pub fn pid(&self, id: usize) -> u32 {
        self.fleet.pid(id)
    }

    /// The next status or readiness before `deadline` (`Ok(None)`: it passed); a dead,
    /// lost or failed agent is an error.
    pub async fn next(&mut self, deadline: Instant) -> Result<Option<Heard>, RunFailure> {
        loop {
            let Some(ev) = self.inbox.next(deadline).await else {
                return Ok(None);
            };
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
                    if self.running && self.restarts.max > 0 {
                        // The process's exit follows (then it is restarted), or the
                        // hang timeout catches a live process without a session.
                        tracing::debug!("agent {id}'s liveliness token went away");
                        continue;
                    }
                    return Err(self.explain_loss(id).await);
                }
                Event::Exited { id, status } if !self.finished[id - 1] || !status.success() => {
                    if self.running && !self.finished[id - 1] && self.restarts.allowed(id) {
                        self.restart(id, &describe(status))?;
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
                    if !ids.is_empty() {
                        return Err(RunFailure::HostLost { host, ids });
                    }
                }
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

/// Timings of one plan.
#[derive(Debug, Clone, Copy)]
pub struct Timings {
    /// From the first spawn to every liveliness token seen.
    pub ready: Duration,
    /// From `Start` to every final status.
    pub run: Duration,
    pub wall: Duration,
    /// Publish-to-receive latency of the samples at the coordinator (p50, p99), µs.
    pub latency_us: Option<(f64, f64)>,
}

/// Runs `plan` with the keys of `info.run_id`, writing its results under `info.dir`
/// and its progress to `out/run.json`.
pub async fn execute(
    session: &zenoh::Session,
    opts: &Options,
    swarm: &Swarm,
    plan: &Plan,
    info: &mut RunInfo,
    out: &Path,
) -> Result<(Report, Vec<PathBuf>, Timings)> {
    let started = Instant::now();
    let dir = info.dir.clone();
    let dir = dir.as_path();
    let run_id = info.run_id.clone();
    let run_id = run_id.as_str();
    write_run_json(out, info)?;
    let keys = RunKeys::new(run_id).map_err(anyhow::Error::msg)?;
    let trace_dir = dir.join("trace");
    if trace_dir.exists() {
        std::fs::remove_dir_all(&trace_dir)
            .with_context(|| format!("removing the old {}", trace_dir.display()))?;
    }
    let (tx, rx) = mpsc::unbounded_channel();
    let (d, m) = (swarm.system.dim(), swarm.system.inputs());
    // Subscribers and our own token before any agent exists.
    let bindings = Bindings::new(swarm.n);
    let inbox = Inbox::open(
        session,
        &keys,
        swarm.n,
        d,
        m,
        Arc::clone(&bindings),
        tx.clone(),
        rx,
    )
    .await?;
    let control = ControlOut::declare(session, &keys, swarm).await?;
    let _slices = SliceServer::declare(session, &keys, swarm, Arc::clone(&bindings)).await?;
    let _token = session
        .liveliness()
        .declare_token(keys.alive_coordinator())
        .await
        .map_err(|e| anyhow::anyhow!("declaring the coordinator's liveliness token: {e}"))?;

    let spec = SpawnSpec {
        program: opts.program.clone(),
        subcommand: opts.subcommand,
        run_id: run_id.to_owned(),
        endpoint: opts.endpoint.clone(),
        dir: dir.to_path_buf(),
        trace_every: opts.trace_every,
        hang_timeout_ms: opts.hang.as_millis() as u64,
        connect_timeout_ms: opts.ready_timeout.as_millis() as u64,
        auth_file: opts.auth_file.clone(),
        tls: opts.tls.clone(),
    };
    let spawned = Instant::now();
    let fleet = Fleet::spawn(session, &spec, swarm.n, opts.hosts.as_ref(), tx).await?;
    info.state = "spawned";
    info.agent_pids = fleet.pids();
    info.agent_hosts = (1..=swarm.n)
        .map(|id| fleet.host_of(id).to_owned())
        .collect();
    write_run_json(out, info)?;
    let mut run = PlanRun {
        swarm,
        plan,
        opts,
        inbox,
        control,
        fleet,
        bindings,
        ready: vec![false; swarm.n],
        finished: vec![false; swarm.n],
        finals: vec![None; swarm.n],
        running: false,
        restarts: super::restart::Restarts::new(swarm.n, opts.max_restarts),
    };
    setup::wait_ready(&mut run).await?;
    let ready = spawned.elapsed();
    setup::send_targets(&mut run).await?;
    setup::initialize(&mut run).await?;
    info.state = "running";
    write_run_json(out, info)?;
    let run_started = Instant::now();
    match opts.mode {
        Mode::Lockstep => lockstep::run(&mut run).await?,
        Mode::Realtime => realtime::run(&mut run).await?,
    }
    let run_time = run_started.elapsed();
    // Restarted agents have new pids.
    info.agent_pids = run.fleet.pids();
    info.state = "finished";
    write_run_json(out, info)?;
    run.control.broadcast(&Control::Stop).await?;
    if !run.fleet.wait_all(Duration::from_secs(2)).await {
        tracing::warn!("some agents did not exit within 2 s of Stop; killing them");
    }
    for (id, pid, status) in run.fleet.failures() {
        tracing::warn!("agent {id} (pid {pid}) {} after the run", describe(status));
    }
    run.fleet
        .finish(session)
        .await
        .context("collecting the remote agents' traces")?;
    let pids = run.fleet.pids();
    let latency_us = control::stats::p50_p99_us(&mut run.inbox.wire.latencies_ns);
    let wall = started.elapsed();
    let mut report = results::assemble(&run, &pids, wall.as_secs_f64())?;
    let linear = crate::linear_plant::compare(swarm, run.plan, &mut report)?;
    let figures = results::write(
        dir,
        swarm,
        run.plan,
        &mut report,
        &run.inbox.wire,
        opts.trace_every,
        opts.tolerance,
        linear.as_deref(),
    )?;
    drop(run);
    Ok((
        report,
        figures,
        Timings {
            ready,
            run: run_time,
            wall,
            latency_us,
        },
    ))
}
