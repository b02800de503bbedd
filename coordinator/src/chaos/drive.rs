//! One chaos run from start to `chaos.json`: the real-time engine with restarts
//! (`coordinator run --mode realtime --restart on-failure`), its one plan stretched
//! to `--seconds` of wall time, the injector beside it on the engine's observer,
//! then the undisturbed reference of the same seed and the end checks.
//!
//! With `--hosts-netns K` it first makes the LAN (`lan.rs`) and moves into its
//! coordinator namespace (SIGINT and SIGTERM blocked until the engine listens for
//! them, so no signal can leave a namespace behind), starts a host daemon per host
//! namespace once the router listens (`daemons.rs`), places the agents on them
//! (round-robin, or the file's `[placement]`), and removes everything at the end.
//!
//! The reference is `simulate`'s, in process (milliseconds, against minutes for a
//! second real-time run): the same swarm, the same seed's initial states, design and
//! channel fates, the same plan; a real-time run without faults differs from it only
//! by its zero-order hold, which the restart tests already hold within 2×.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use tokio::sync::mpsc;

use super::channel;
use super::checks::{self, DETECT_SLACK, MEMORY_BASE_KIB, MEMORY_PER_SAMPLE_B};
use super::daemons::{self, Daemons, HostCtl};
use super::inject::{HostActions, HostMap, Injector};
use super::lan::{self, Lan};
use super::leftovers;
use super::memory::{Sampler, SAMPLE_EVERY};
use super::os;
use super::record::{ChaosReport, Errors, Memory, Spread, Totals};
use super::schedule::{self, Planned};
use super::spec::{self, FaultRate};
use crate::engine::{self, Observer, RunEvent, RunOptions};

/// Before the first fault: the start's lead time and a few instants of formation.
pub const WARMUP: Duration = Duration::from_secs(3);
/// Kept free of new faults at the end, beyond the hang timeout and its slack: time
/// for the last replacement to resume before the agents' final statuses.
pub const COOLDOWN: Duration = Duration::from_secs(4);
/// How long every agent pid may take to vanish after the run.
const REAP_WAIT: Duration = Duration::from_secs(5);

/// A chaos run's options: the engine's (config, scenario, timeouts, …) and the faults.
pub struct ChaosOptions {
    pub run: RunOptions,
    /// Whether `--scenario` was given (else the file's first scenario runs).
    pub scenario_given: bool,
    pub seconds: f64,
    pub seed: u64,
    pub rates: Vec<FaultRate>,
    /// `--hosts-netns K`: the agents on K host daemons in network namespaces.
    pub hosts_netns: Option<usize>,
}

/// What a chaos run left.
pub struct Outcome {
    pub report: ChaosReport,
    pub path: PathBuf,
}

/// The seeded faults of a run of `seconds` with hang timeout `hang`.
pub fn plan_faults(
    rates: &[FaultRate],
    seconds: f64,
    hang: Duration,
    seed: u64,
) -> Result<Vec<Planned>> {
    if !(seconds.is_finite() && seconds > 0.0) {
        bail!("--seconds must be a positive number, not {seconds}");
    }
    let end = Duration::from_secs_f64(seconds);
    let extra = rates
        .iter()
        .map(|r| schedule::extra_tail(r.kind, hang))
        .max()
        .unwrap_or_default();
    let tail = hang + DETECT_SLACK + COOLDOWN + extra;
    let need = WARMUP + tail + Duration::from_secs(1);
    if end < need {
        bail!(
            "--seconds {seconds} is too short for faults with a {} ms hang timeout: at least \
             {:.0} s (warm-up {} s, the hang timeout + {} s to detect, {} s to rejoin, {:.1} s \
             for a link or host fault to end)",
            hang.as_millis(),
            need.as_secs_f64().ceil(),
            WARMUP.as_secs(),
            DETECT_SLACK.as_secs(),
            COOLDOWN.as_secs(),
            extra.as_secs_f64()
        );
    }
    Ok(schedule::plan(rates, WARMUP, end - tail, hang, seed))
}

/// Runs the chaos run and writes `chaos.json` in the run's output directory.
pub fn run(opts: ChaosOptions) -> Result<Outcome> {
    let hang = opts.run.hang_timeout;
    spec::check_hosts(&opts.rates, opts.hosts_netns)?;
    let planned = plan_faults(&opts.rates, opts.seconds, hang, opts.seed)?;
    let restarting = planned.iter().filter(|p| p.kind.restarts()).count() as u32;
    let mut run_opts = opts.run.clone();
    let names: Vec<String> = (1..=opts.hosts_netns.unwrap_or(0))
        .map(daemons::name)
        .collect();
    if opts.hosts_netns.is_some() {
        if run_opts.listen.is_some() {
            bail!("--listen and --hosts-netns: with host namespaces the router listens on the run's LAN");
        }
        run_opts.listen = Some(format!("tcp/{}:0", lan::COORDINATOR_IP));
        run_opts.hosts = Some(names.clone());
    }
    run_opts.mode = wire::Mode::Realtime;
    run_opts.restart_on_failure = Some(true);
    let max_restarts = run_opts.max_restarts.unwrap_or(restarting.max(1));
    run_opts.max_restarts = Some(max_restarts);
    let (tx, rx) = mpsc::unbounded_channel();
    run_opts.observer = Some(Observer::new(move |e| {
        let _ = tx.send((Instant::now(), e));
    }));
    let mut prepared = engine::prepare(&run_opts)?;
    if prepared.plans.len() > 1 {
        if opts.scenario_given {
            bail!(
                "--scenario {} selects {} plans: a chaos run drives one scenario",
                run_opts.scenario,
                prepared.plans.len()
            );
        }
        prepared.plans.truncate(1);
    }
    let dt = prepared.swarm.dt;
    let steps = (opts.seconds * run_opts.speedup / dt).ceil() as usize;
    prepared.plans[0].steps = steps.max(1);
    let plan = prepared.plans[0].clone();
    let n = prepared.swarm.n;
    // The loss bursts go into the channel model before any slice is encoded: the
    // agents and the reference below apply the same fates.
    let period_s = dt / run_opts.speedup;
    let bursts = channel::bursts(&planned, period_s);
    prepared.swarm.network.bursts = bursts.clone();
    let host_map = HostMap {
        of_agent: match &names[..] {
            [] => Vec::new(),
            _ => prepared
                .swarm
                .placement
                .assign(&names, n)?
                .into_iter()
                .map(|h| h + 1)
                .collect(),
        },
        names: names.clone(),
    };
    let mut inj = Injector::new(planned, n, hang, opts.seed, host_map);
    channel::file_bursts(&mut inj.faults, &bursts, period_s);

    let children_before = leftovers::children();
    // The namespaces, entered before any thread exists; no signal may kill this
    // process until the engine listens for them (then the guard's drop removes them).
    let lan = match opts.hosts_netns {
        Some(k) => {
            os::block_stop_signals(true);
            os::become_subreaper();
            let lan = Lan::create(k)?;
            lan.enter_coordinator()?;
            Some(lan)
        }
        None => None,
    };
    let mut sampler = Sampler::new();
    let result =
        net::runtime(2)?.block_on(drive(&prepared, &mut inj, &mut sampler, rx, lan.as_ref()));
    let tag = lan.as_ref().map(|l| l.tag().to_owned());
    drop(lan);
    os::block_stop_signals(false);
    let left_namespaces = tag
        .as_deref()
        .map(lan::leftover_namespaces)
        .unwrap_or_default();
    // The end of the run is its last sample while the instants went on: the results
    // after them (trace stitching, figures, drawn from every agent's trace at once)
    // are not memory the run kept (100 agents over 10 minutes: 39 MB at the last
    // sample, 88 MB after the figures).
    let rss_end_kib = sampler.coordinator_last_kib().or_else(os::rss_kib);
    // Every pid the run had, gone (the engine reaps its children on every path), and
    // nothing in their process groups nor any other child of this process.
    let deadline = Instant::now() + REAP_WAIT;
    let (left_pids, strays) = loop {
        for &p in &inj.seen_pids {
            os::reap(p);
        }
        let left: Vec<u32> = inj
            .seen_pids
            .iter()
            .copied()
            .filter(|&p| os::exists(p))
            .collect();
        let strays = leftovers::stray_processes(&inj.seen_pids, &children_before);
        if (left.is_empty() && strays.is_empty()) || Instant::now() >= deadline {
            break (left, strays);
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let socket = run_opts
        .listen
        .as_deref()
        .map(leftovers::socket_files)
        .unwrap_or_default();
    let left_files = leftovers::files(&prepared.out, &socket);
    let reference = crate::in_process::simulate_plan(&prepared.swarm, &plan)
        .context("the undisturbed reference (simulate)")?
        .report;
    let (report, run_error) = match result {
        Ok(mut reports) => (reports.pop(), None),
        Err(e) => (None, Some(format!("{e:#}"))),
    };
    let dir = prepared.out.join(&plan.name);
    let wire_events = report
        .as_ref()
        .and_then(|_| read_events(&dir.join("events.csv"), n).ok());
    if let Some(ev) = &wire_events {
        channel::count_bursts(&mut inj.faults, &prepared.swarm, ev);
    }
    let samples: u64 = report.as_ref().map_or(0, |r| {
        r.agents
            .iter()
            .filter_map(|a| a.wire.as_ref().map(|w| w.events_counted + 1))
            .sum()
    });
    let memory = Memory {
        rss_start_kib: inj.rss_start_kib,
        rss_end_kib,
        bound_kib: MEMORY_BASE_KIB + samples * MEMORY_PER_SAMPLE_B / 1024,
        // The second and the last third's medians are a third of the run apart.
        series: sampler.summary(samples * MEMORY_PER_SAMPLE_B / 1024 / 3),
    };
    let errors = Errors {
        leader: report.as_ref().map(|r| r.final_leader_error),
        follower: report.as_ref().map(|r| r.final_follower_error),
        reference_leader: reference.final_leader_error,
        reference_follower: reference.final_follower_error,
    };
    let checks = checks::run_all(&checks::Inputs {
        faults: &inj.faults,
        unplanned: &inj.unplanned,
        run_error: run_error.as_deref(),
        report: report.as_ref(),
        wire_events: wire_events.as_deref(),
        left_pids: &left_pids,
        strays: &strays,
        left_files: &left_files,
        left_namespaces: &left_namespaces,
        made_namespaces: tag.is_some(),
        memory: &memory,
        errors,
        hang,
        ready_timeout: run_opts.ready_timeout,
        swarm: &prepared.swarm,
        steps: plan.steps as u64,
        resumed_from: &inj.resumed_from,
    });
    let totals = totals(&inj, report.as_ref(), opts.seconds);
    let chaos = ChaosReport {
        config: run_opts.config.display().to_string(),
        scenario: plan.name.clone(),
        run_id: prepared.base_run_id.clone(),
        seed: opts.seed,
        seconds: opts.seconds,
        speedup: run_opts.speedup,
        agents: n,
        hang_timeout_ms: hang.as_millis() as u64,
        ready_timeout_ms: run_opts.ready_timeout.as_millis() as u64,
        max_restarts,
        rates: opts.rates.clone(),
        faults: inj.faults.clone(),
        unplanned: inj.unplanned.clone(),
        totals,
        memory,
        errors,
        run_error,
        passed: checks.iter().all(|c| c.ok),
        checks,
    };
    std::fs::create_dir_all(&prepared.out)
        .with_context(|| format!("creating {}", prepared.out.display()))?;
    let path = prepared.out.join("chaos.json");
    let text = serde_json::to_string_pretty(&chaos).context("serializing chaos.json")?;
    std::fs::write(&path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
    Ok(Outcome {
        report: chaos,
        path,
    })
}

/// The engine's run with the injector on its events and timers and the memory
/// sampler on its interval, until the run ends (done, failed, or interrupted by
/// SIGINT/SIGTERM).
async fn drive(
    prepared: &engine::Prepared,
    inj: &mut Injector,
    sampler: &mut Sampler,
    mut rx: mpsc::UnboundedReceiver<(Instant, RunEvent)>,
    lan: Option<&Lan>,
) -> Result<Vec<report::Report>> {
    let mut signals = crate::process::signals::Signals::new();
    // Listened for now: a SIGINT or SIGTERM ends the run, and the guards clean up.
    os::block_stop_signals(false);
    let (session, endpoint) = engine::open_session(prepared).await?;
    let mut ctl = match lan {
        Some(lan) => {
            let namespaces: Vec<String> = (1..=inj.host_count()).map(|k| lan.host_ns(k)).collect();
            let daemons = Daemons::start(&namespaces, &endpoint, &prepared.out.join("hosts"))?;
            for k in 1..=namespaces.len() {
                inj.seen_pids.insert(daemons.pid(k));
            }
            Some(HostCtl { lan, daemons })
        }
        None => None,
    };
    let result = {
        let run = engine::run_on(prepared, &session, &endpoint, signals.recv());
        tokio::pin!(run);
        let mut every = tokio::time::interval(SAMPLE_EVERY);
        every.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        loop {
            let wake = inj
                .next_wake()
                .map(tokio::time::Instant::from_std)
                .unwrap_or_else(|| tokio::time::Instant::now() + Duration::from_secs(3600));
            tokio::select! {
                biased;
                Some((at, ev)) = rx.recv() => inj.on_event(ev, at),
                _ = tokio::time::sleep_until(wake) => {
                    inj.on_timer(Instant::now(), ctl.as_mut().map(|c| c as &mut dyn HostActions))
                }
                _ = every.tick() => {
                    let (t0, pids) = inj.live();
                    sampler.sample(t0, pids, Instant::now());
                }
                r = &mut run => break r,
            }
        }
    };
    while let Ok((at, ev)) = rx.try_recv() {
        inj.on_event(ev, at);
    }
    if let Err(e) = &result {
        inj.run_failed(&format!("{e:#}"), Instant::now());
    }
    inj.finish(
        Instant::now(),
        ctl.as_mut().map(|c| c as &mut dyn HostActions),
    );
    // The daemons stop (each kills its agents) before the router goes.
    drop(ctl);
    let _ = tokio::time::timeout(Duration::from_secs(1), session.close()).await;
    result
}

/// `events.csv` (`agent,k,t`) as the instants counted per agent.
fn read_events(path: &std::path::Path, n: usize) -> Result<Vec<Vec<u64>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut out = vec![Vec::new(); n];
    for line in text.lines().skip(1) {
        let mut cols = line.split(',');
        let (Some(a), Some(k)) = (cols.next(), cols.next()) else {
            continue;
        };
        let (a, k): (usize, u64) = (a.parse()?, k.parse()?);
        if let Some(v) = a.checked_sub(1).and_then(|i| out.get_mut(i)) {
            v.push(k);
        }
    }
    Ok(out)
}

fn totals(inj: &Injector, report: Option<&report::Report>, seconds: f64) -> Totals {
    let injected = inj.faults.iter().filter(|f| f.injected_s.is_some());
    let mut by_kind = std::collections::BTreeMap::new();
    for f in injected.clone() {
        *by_kind.entry(f.kind).or_insert(0) += 1;
    }
    let wires: Vec<&report::AgentWire> = report
        .map(|r| r.agents.iter().filter_map(|a| a.wire.as_ref()).collect())
        .unwrap_or_default();
    Totals {
        planned: inj.faults.len(),
        injected: by_kind,
        detected: inj.faults.iter().filter(|f| f.detected_s.is_some()).count(),
        restarts: wires.iter().map(|w| w.restarts).sum(),
        faults_per_minute: injected.clone().count() as f64 * 60.0 / seconds,
        detection: Spread::of(
            injected
                .clone()
                .filter(|f| f.kind.restarts())
                .filter_map(|f| f.detection_ms())
                .collect(),
        ),
        rejoin: Spread::of(injected.filter_map(|f| f.rejoin_ms()).collect()),
        events_counted: wires.iter().map(|w| w.events_counted).sum(),
        events_reported: wires.iter().map(|w| w.events_reported).sum(),
        foreign_samples_rejected: wires.iter().map(|w| w.foreign_on_key).sum(),
    }
}
