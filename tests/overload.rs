//! Overload that says so (issue 21, item 3), with real agent processes over Zenoh on
//! loopback: a real-time run this 2-core machine cannot keep (a generated swarm of
//! 100 agents asked for 2000 ticks/s each) stops within a bounded time, exits
//! nonzero with a message naming the rate it sustained, and still writes
//! `report.json` with its `pace` and exact counts (every event seen on the wire is
//! one the agent reports, for the instants it ran), leaving no agent process
//! behind; with `--allow-overload` an overloaded run carries on to its end and
//! reports the lag; and a run the machine keeps is never flagged.

mod runtime_support;

use std::path::Path;
use std::time::Duration;

use report::Report;
use runtime_support::*;

/// Every event counted on the wire is one the agent reports, and back.
fn assert_counts_exact(r: &Report) {
    for a in &r.agents {
        let w = a.wire.as_ref().expect("wire figures");
        assert_eq!(
            w.events_counted, w.events_reported,
            "agent {}: events on the wire vs reported",
            a.id
        );
        assert_eq!(a.events, w.events_reported, "agent {}", a.id);
    }
}

/// The agents of the finished run in `out` are all gone.
fn assert_no_orphans(out: &Path) {
    let run: serde_json::Value =
        serde_json::from_str(&read(&out.join("run.json"))).expect("run.json");
    let pids = agent_pids(&run);
    assert!(!pids.is_empty());
    wait_gone(&pids, Duration::from_secs(5));
}

/// The ticks per second named in "the swarm kept X ticks/s of the Y asked".
fn rate_named(stderr: &str) -> Option<(f64, f64)> {
    let rest = stderr.split("the swarm kept ").nth(1)?;
    let (kept, rest) = rest.split_once(" ticks/s of the ")?;
    let asked = rest.split_once(" asked")?.0;
    Some((kept.parse().ok()?, asked.parse().ok()?))
}

#[test]
fn an_overloaded_run_stops_early_naming_the_rate_it_kept() {
    let _guard = serial();
    let tmp = tempfile::tempdir().unwrap();
    // 100 agents, 12,000 instants at 2000 ticks/s each: 6 s of wall time asked.
    let config = generate(tmp.path(), 100, 5, 120.0);
    let out = tmp.path().join("run");
    let cfg = config.to_string_lossy().into_owned();
    let mut c = Coordinator::start(
        &[
            "run",
            &cfg,
            "--scenario",
            "nominal",
            "--mode",
            "realtime",
            "--speedup",
            "20",
            "--trace-every",
            "100",
        ],
        &out,
    );
    let running = c.wait_state("running", Duration::from_secs(60));
    drop(running);
    let started = std::time::Instant::now();
    let f = c.wait(Duration::from_secs(60));
    let after_start = started.elapsed();
    assert!(
        !f.status.success(),
        "an overloaded run succeeded:\n{}",
        f.stdout
    );
    let (kept, asked) = rate_named(&f.stderr)
        .unwrap_or_else(|| panic!("no rate named in the error:\n{}", f.stderr));
    assert_eq!(asked, 2000.0, "{}", f.stderr);
    // Either the agents fell behind their clocks (the rate kept under 90 %) or the
    // router fell behind the agents (a backlog: the rate kept, most messages late;
    // since event samples are not express, a busy link batches them and the agents
    // keep up to ~98 % here). The message names the rate either way.
    assert!(kept > 0.0 && kept <= 1.05 * asked, "{}", f.stderr);
    assert!(f.stderr.contains("--allow-overload"), "{}", f.stderr);
    assert!(!f.stderr.contains(" hung"), "said as a hang:\n{}", f.stderr);
    // Stopped early: well before the 6 s asked would have run at the rate kept.
    assert!(
        after_start < Duration::from_secs(25),
        "stopped {after_start:?} after the start"
    );
    let r = report(&out, "nominal");
    let pace = r.pace.as_ref().expect("report.json has a pace");
    assert!(pace.overloaded && pace.stopped && !pace.allowed, "{pace:?}");
    // Stopped from the first window's probe, the report may hold that window only.
    assert!(
        !pace.windows.is_empty() && pace.windows.iter().any(|w| w.overloaded),
        "{pace:?}"
    );
    let (lo, hi) = pace.instants_run.expect("instants run");
    assert!(hi < r.steps as u64, "stopped at {lo}–{hi} of {}", r.steps);
    assert_counts_exact(&r);
    assert!(!out.join("nominal").join("trace.csv").exists());
    assert_no_orphans(&out);
    eprintln!(
        "overloaded run: stopped {after_start:?} after running, kept {kept} of {asked} ticks/s, \
         instants {lo}–{hi} of {}",
        r.steps
    );
}

#[test]
fn allow_overload_carries_on_and_reports_the_lag() {
    let _guard = serial();
    let tmp = tempfile::tempdir().unwrap();
    // 100 agents, 2000 instants at 1000 ticks/s each: 2 s asked.
    let config = generate(tmp.path(), 100, 5, 20.0);
    let out = tmp.path().join("run");
    let cfg = config.to_string_lossy().into_owned();
    let f = run_ok(
        &[
            "run",
            &cfg,
            "--scenario",
            "nominal",
            "--mode",
            "realtime",
            "--speedup",
            "10",
            "--trace-every",
            "100",
            "--allow-overload",
            // One agent starved at the very start can be silent past 1 s before the
            // watch has heard enough of the others to call it the overload (seen
            // once in four runs); this test is about the report of the lag.
            "--hang-timeout-ms",
            "3000",
        ],
        &out,
        Duration::from_secs(120),
    );
    let r = report(&out, "nominal");
    let pace = r.pace.as_ref().expect("report.json has a pace");
    assert!(pace.allowed && !pace.stopped, "{pace:?}");
    let worst = pace.worst_window().expect("a worst window");
    // Behind by either of the watch's two signs: the rate (below min_fraction), or a
    // backlog at nearly the full rate (most messages late, their p99 lag beyond the
    // limit: engine/pace.rs's BACKLOG_SHARE = 0.5), as a fast start gives.
    let behind = worst.rate_fraction < pace.min_fraction
        || (worst.late_share > 0.5 && worst.lag_p99_ms > pace.lag_limit_ms);
    assert!(worst.overloaded && behind, "not behind? {pace:?}");
    assert_eq!(pace.instants_run, Some((r.steps as u64, r.steps as u64)));
    assert!(
        f.stdout.contains("pace: 1000 ticks/s asked"),
        "{}",
        f.stdout
    );
    assert!(f.stdout.contains("worst window"), "{}", f.stdout);
    assert_counts_exact(&r);
    assert!(out.join("nominal").join("trace.csv").exists());
    assert_no_orphans(&out);
    eprintln!(
        "allowed overload: {:?}, worst window {:.1} ticks/s, p99 lag {:.0} ms",
        f.elapsed, worst.rate, worst.lag_p99_ms
    );
}

#[test]
fn a_run_the_machine_keeps_is_not_flagged() {
    let _guard = serial();
    let tmp = tempfile::tempdir().unwrap();
    // Case 1 at 400 ticks/s for 6 s: three windows.
    let config = with_duration("case1-state.toml", 24.0, tmp.path());
    let out = tmp.path().join("run");
    let cfg = config.to_string_lossy().into_owned();
    let f = run_ok(
        &[
            "run",
            &cfg,
            "--scenario",
            "nominal",
            "--mode",
            "realtime",
            "--speedup",
            "4",
        ],
        &out,
        Duration::from_secs(60),
    );
    let r = report(&out, "nominal");
    let pace = r.pace.as_ref().expect("report.json has a pace");
    assert!(!pace.overloaded && !pace.stopped && pace.message.is_none());
    assert!(pace.windows.len() >= 2, "{pace:?}");
    for w in &pace.windows {
        assert!(!w.overloaded, "{w:?}");
        assert!(w.rate_fraction > 0.95, "{w:?}");
    }
    assert!(!f.stderr.contains("overloaded"), "{}", f.stderr);
    assert_counts_exact(&r);
    assert_no_orphans(&out);
}
