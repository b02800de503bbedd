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
use wire::{Control, Mode};

use super::control::ControlOut;
use super::fleet::Fleet;
use super::inbox::Inbox;
use super::router::{write_run_json, RunInfo, RunJson};
use super::slices::{Bindings, SliceServer};
use super::state::{Options, PlanRun};
use super::{lockstep, realtime, results, setup};
use crate::process::children::{describe, SpawnSpec};
use crate::process::plants::{PlantContext, Plants};

/// Timings of one plan.
#[derive(Debug, Clone, Copy)]
pub struct Timings {
    /// From the first spawn to the last (every local agent process started, every
    /// host's spawn order acknowledged): the part of `ready` this process's own loop
    /// takes.
    pub spawn: Duration,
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
    // The recording before any agent exists (its file was checked in `prepare`).
    let recording = match &opts.record {
        Some(base) => {
            let path = crate::recording::plan_path(base, &plan.name, info.plans.len());
            let meta = crate::recording::meta(swarm, plan, info.mode, run_id, &opts.config);
            Some(crate::recording::live::Live::create(
                &path, swarm, meta, run_id, opts.mode,
            )?)
        }
        None => None,
    };
    let mut inbox = Inbox::open(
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
    inbox.tap = recording.as_ref().map(|r| r.tap());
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
        plant_timeout_ms: opts.plants_timeout.as_millis() as u64,
    };
    let spawned = Instant::now();
    let fleet = Fleet::spawn(session, &spec, swarm.n, opts.hosts.as_ref(), tx).await?;
    let spawn = spawned.elapsed();
    // Killed and reaped when the plan ends, like the agents.
    let _plants = match &opts.plant_cmd {
        Some(template) => Some(Plants::spawn(
            template,
            &PlantContext {
                endpoint: &opts.endpoint,
                run_id,
                config: &opts.config,
                dir,
            },
            &(0..swarm.n)
                .map(|i| design::slice_of(swarm, i).p0)
                .collect::<Vec<_>>(),
        )?),
        None => None,
    };
    info.state = "spawned";
    info.agent_pids = fleet.pids();
    info.agent_incarnations = vec![0; swarm.n];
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
        restarts: super::state::Restarts::new(swarm.n, opts.max_restarts),
        run_json: RunJson {
            out: out.to_path_buf(),
            info: info.clone(),
        },
        stopping: false,
        stopped_for: None,
        hosts_down: Default::default(),
        queued: Default::default(),
    };
    setup::wait_ready(&mut run).await?;
    let ready = spawned.elapsed();
    setup::send_targets(&mut run).await?;
    // The members' sessions in run.json before `initialize` broadcasts them: a
    // monitor that attaches after the broadcast finds them there.
    run.run_json.info.agent_sources = run
        .bindings
        .all()
        .map(|all| all.iter().map(wire::listener::source_hex).collect())
        .unwrap_or_default();
    run.run_json.write()?;
    setup::initialize(&mut run).await?;
    run.run_json.info.state = "running";
    run.run_json.write()?;
    super::observe::emit(&opts.observer, || super::RunEvent::Running {
        pids: run.fleet.pids(),
    });
    let run_started = Instant::now();
    let run_started_ns = net::unix_ns();
    match opts.mode {
        Mode::Lockstep => lockstep::run(&mut run).await?,
        Mode::Realtime => realtime::run(&mut run).await?,
    }
    let run_time = run_started.elapsed();
    // Restarted agents have new pids (already written at each restart).
    run.run_json.info.agent_pids = run.fleet.pids();
    run.run_json.info.state = "finished";
    run.run_json.write()?;
    *info = run.run_json.info.clone();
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
    let latency_us = run.inbox.wire.latencies.p50_p99_us();
    let wall = started.elapsed();
    let mut report = results::assemble(&run, &pids, wall.as_secs_f64())?;
    report.pace = run.inbox.pace.take().map(|watch| {
        let done = run.finals.iter().flatten().map(|f| f.steps_done);
        let instants = done.clone().min().zip(done.max());
        watch.finish(
            net::unix_ns(),
            opts.allow_overload,
            run.stopped_for.is_some(),
            instants,
        )
    });
    let linear = crate::in_process::linear_comparison(swarm, run.plan, &mut report)?;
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
    // Restarted agents' traces were stitched whole by `results::write` (figures
    // written), or could not be (none).
    let restarted = report
        .agents
        .iter()
        .any(|a| a.wire.as_ref().is_some_and(|w| w.restarts > 0));
    let traced = (!restarted || !figures.is_empty()) && run.stopped_for.is_none();
    let stopped_for = run.stopped_for.take();
    // Not stopped, yet overloaded without --allow-overload: found as the run ended,
    // judging its last windows after its last tick (`PaceWatch::end`; an overload
    // found while it ran always stops it). Every instant ran; the run fails all the same.
    let overloaded_at_end = report
        .pace
        .as_ref()
        .filter(|p| p.overloaded && !p.stopped && !p.allowed)
        .and_then(|p| p.message.clone());
    drop(run);
    if let Some(recording) = recording {
        let path = recording.path().to_path_buf();
        let stats = recording
            .finish(
                dir,
                swarm,
                plan,
                opts.trace_every,
                traced,
                run_started_ns,
                opts.speedup,
            )
            .with_context(|| format!("writing the recording {}", path.display()))?;
        if !opts.quiet {
            println!(
                "recording {} ({} messages, {:.1} MB)",
                path.display(),
                stats.total(),
                stats.bytes as f64 / 1e6
            );
        }
    }
    if let Some(message) = stopped_for {
        // The results are written; the run still fails, saying why.
        anyhow::bail!(
            "{message} (results of the instants run in {})",
            dir.display()
        );
    }
    if let Some(message) = overloaded_at_end {
        anyhow::bail!(
            "{message} (found as the run ended, when its last window was judged: every \
             instant ran, the counts are exact, results in {})",
            dir.display()
        );
    }
    Ok((
        report,
        figures,
        Timings {
            spawn,
            ready,
            run: run_time,
            wall,
            latency_us,
        },
    ))
}
