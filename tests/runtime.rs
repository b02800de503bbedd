//! The swarm runtime with real processes on loopback (issue 3): `coordinator run`
//! spawns one agent process per agent, talking over Zenoh.
//!
//! - lockstep equals `simulate` bit for bit (events, instants, final states, adaptive
//!   parameters, events.csv, trace.csv), for every scenario of both cases, and for a
//!   maneuver whose targets switch mid-run;
//! - every sample an agent reports was seen on the wire by the coordinator;
//! - real time converges like the reference, with event rates within 1.5× of it;
//!
//! How the runtime fails (killed, stopped agents and coordinators, config errors) is
//! in `failures.rs`; strangers on the router (foreign, replayed and malformed
//! samples, forged control and status) in `strangers.rs`.
//!
//! Ports are chosen at run time, multicast scouting is off, every wait has a deadline,
//! and the swarms run one at a time (a global mutex: these are 2-core machines).

mod runtime_support;

use std::path::Path;
use std::time::Duration;

use design::config::Swarm;
use report::Report;
use runtime_support::*;

fn bits(xs: &[f64]) -> Vec<u64> {
    xs.iter().map(|x| x.to_bits()).collect()
}

fn opt_bits(x: Option<f64>) -> Option<u64> {
    x.map(f64::to_bits)
}

/// Every agent's wire figures agree with its own report: each event it counted was
/// seen on the wire by the coordinator.
fn assert_wire_consistent(r: &Report) {
    let control = r.control.as_ref().expect("a run report has control totals");
    assert!(control.sent > 0 && control.received > 0, "{control:?}");
    for a in &r.agents {
        let w = a.wire.as_ref().expect("a run report has wire figures");
        assert_eq!(
            w.events_counted, w.events_reported,
            "{}: agent {} events on the wire vs reported",
            r.scenario, a.id
        );
        assert_eq!(
            w.events_reported, a.events,
            "{}: agent {}",
            r.scenario, a.id
        );
        assert!(w.pid > 0);
        assert!(w.bytes_sent > 0, "agent {} sent nothing", a.id);
    }
    let mut pids: Vec<u32> = r
        .agents
        .iter()
        .filter_map(|a| a.wire.as_ref().map(|w| w.pid))
        .collect();
    pids.sort_unstable();
    pids.dedup();
    assert_eq!(pids.len(), r.agents.len(), "one process per agent");
}

/// Lockstep result of `scenario` under `run` equals the reference under `sim`.
/// `malformed`: how many malformed samples the coordinator must have counted.
fn assert_same_as_simulate(sim: &Path, run: &Path, scenario: &str, malformed: u64) {
    let a = report(sim, scenario);
    let b = report(run, scenario);
    assert_eq!(b.mode, "lockstep");
    assert_eq!(a.steps, b.steps);
    assert_eq!(a.agents.len(), b.agents.len());
    for (x, y) in a.agents.iter().zip(&b.agents) {
        assert_eq!(x.events, y.events, "{scenario}: agent {} event count", x.id);
        assert_eq!(
            bits(&x.final_state),
            bits(&y.final_state),
            "{scenario}: agent {} final state {:?} vs {:?}",
            x.id,
            x.final_state,
            y.final_state
        );
        for (p, q) in [
            (x.adaptive.gamma, y.adaptive.gamma),
            (x.adaptive.varphi, y.adaptive.varphi),
            (x.adaptive.phi, y.adaptive.phi),
            (x.adaptive.d, y.adaptive.d),
        ] {
            assert_eq!(
                opt_bits(p),
                opt_bits(q),
                "{scenario}: agent {} adaptive",
                x.id
            );
        }
        assert_eq!(x.min_inter_event_s, y.min_inter_event_s);
    }
    assert_eq!(
        a.final_follower_error.to_bits(),
        b.final_follower_error.to_bits()
    );
    // The same events at the same instants (events.csv comes from the wire), and
    // the same states at every instant.
    for file in ["events.csv", "trace.csv"] {
        let (p, q) = (sim.join(scenario).join(file), run.join(scenario).join(file));
        assert!(
            read(&p) == read(&q) && !read(&p).is_empty(),
            "{scenario}: {file} differs between {} and {}",
            p.display(),
            q.display()
        );
    }
    assert_wire_consistent(&b);
    assert_eq!(
        b.control.as_ref().map(|c| c.malformed_samples),
        Some(malformed)
    );
}

#[test]
fn lockstep_equals_simulate_case1_full_length() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = config("case1-state.toml");
    let (sim, run) = (tmp.path().join("sim"), tmp.path().join("run"));
    simulate(&cfg, "all", &sim);
    let cfg_s = cfg.to_string_lossy().into_owned();
    let f = run_ok(&["run", &cfg_s], &run, Duration::from_secs(90));
    assert!(
        f.stderr.contains("listening on tcp/127.0.0.1:"),
        "{}",
        f.stderr
    );
    for row in CASE1 {
        assert_same_as_simulate(&sim, &run, row, 0);
        assert!(
            f.stdout.contains(&format!("scenario {row} (lockstep")),
            "{}",
            f.stdout
        );
        // The README's main command leaves every figure of every scenario.
        for stem in coordinator::figures::FIGURES {
            let png = std::fs::read(run.join(row).join(format!("{stem}.png"))).unwrap_or_default();
            assert!(
                png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 10_000,
                "{row}/{stem}.png is missing or trivial ({} bytes)",
                png.len()
            );
            let svg = read(&run.join(row).join(format!("{stem}.svg")));
            assert!(
                svg.contains("</svg>") && svg.len() > 5_000,
                "{row}/{stem}.svg"
            );
        }
    }
    let summary = read(&run.join("summary.md"));
    assert!(
        summary.contains("| 1 | leader | 26 | 26 | 26 | 2.6 |"),
        "summary.md lists the events beside Table 2:\n{summary}"
    );
    assert!(
        f.stdout.contains("paper"),
        "the table against the paper:\n{}",
        f.stdout
    );
    eprintln!("case 1, 6 scenarios, lockstep: {:?}", f.elapsed);
}

#[test]
fn lockstep_equals_simulate_case2_every_scenario() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = with_duration("case2-output.toml", 6.0, tmp.path());
    let (sim, run) = (tmp.path().join("sim"), tmp.path().join("run"));
    simulate(&cfg, "all", &sim);
    let cfg_s = cfg.to_string_lossy().into_owned();
    let f = run_ok(
        &["run", &cfg_s, "--scenario", "all"],
        &run,
        Duration::from_secs(60),
    );
    for row in CASE2 {
        assert_same_as_simulate(&sim, &run, row, 0);
    }
    eprintln!("case 2, 6 scenarios of 6 s, lockstep: {:?}", f.elapsed);
}

#[test]
fn lockstep_maneuvers_equal_simulate() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    for (name, selector, plan) in [
        ("case1-state.toml", "tour", "tour"),
        ("case2-output.toml", "nominal,scale-up", "nominal+scale-up"),
    ] {
        let cfg = with_duration(name, 2.0, tmp.path());
        let (sim, run) = (
            tmp.path().join(format!("sim-{plan}")),
            tmp.path().join(format!("run-{plan}")),
        );
        simulate(&cfg, selector, &sim);
        let cfg_s = cfg.to_string_lossy().into_owned();
        run_ok(
            &["run", &cfg_s, "--scenario", selector],
            &run,
            Duration::from_secs(60),
        );
        assert_same_as_simulate(&sim, &run, plan, 0);
        // The targets switched mid-run: every leader broadcast at the switch.
        let swarm = Swarm::load(&cfg).expect("config");
        let events = read(&run.join(plan).join("events.csv"));
        for l in swarm.leaders() {
            assert!(
                events.contains(&format!("\n{},{},", l + 1, swarm.steps)),
                "{plan}: leader {} has no event at the switch (instant {})",
                l + 1,
                swarm.steps
            );
        }
    }
}

/// Runs `config` in real time with `--speedup 5` and checks convergence and rates.
fn realtime_converges(name: &str, leader_tol: f64, follower_tol: f64) {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = config(name);
    let (sim, run) = (tmp.path().join("sim"), tmp.path().join("run"));
    simulate(&cfg, "nominal", &sim);
    let cfg_s = cfg.to_string_lossy().into_owned();
    let f = run_ok(
        &[
            "run",
            &cfg_s,
            "--scenario",
            "nominal",
            "--mode",
            "realtime",
            "--speedup",
            "5",
        ],
        &run,
        Duration::from_secs(60),
    );
    let reference = report(&sim, "nominal");
    let rt = report(&run, "nominal");
    assert_eq!(rt.mode, "realtime");
    assert!(
        rt.final_leader_error < leader_tol && rt.final_follower_error < follower_tol,
        "{name}: real-time errors {} / {}",
        rt.final_leader_error,
        rt.final_follower_error
    );
    assert_wire_consistent(&rt);
    for (x, y) in reference.agents.iter().zip(&rt.agents) {
        let ratio = y.events as f64 / x.events as f64;
        assert!(
            (1.0 / 1.5..=1.5).contains(&ratio),
            "{name}: agent {} has {} events in real time vs {} in lockstep",
            x.id,
            y.events,
            x.events
        );
        let w = y.wire.as_ref().expect("wire figures");
        assert!(w.tick_overruns.is_some(), "real time reports tick overruns");
        let (p50, p99) = (
            w.latency_p50_us.expect("p50"),
            w.latency_p99_us.expect("p99"),
        );
        assert!(
            p50 > 0.0 && p99 >= p50,
            "agent {}: latency {p50} / {p99} µs",
            y.id
        );
    }
    eprintln!(
        "{name} real time ×5: {:?}, errors {:.2e} / {:.2e}",
        f.elapsed, rt.final_leader_error, rt.final_follower_error
    );
}

#[test]
fn realtime_case1_converges_like_the_reference() {
    realtime_converges("case1-state.toml", 1e-2, 1e-2);
}

#[test]
fn realtime_case2_converges_like_the_reference() {
    realtime_converges("case2-output.toml", 1e-2, 0.1);
}
