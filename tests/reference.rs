//! The in-process reference run of the paper's twelve rows (Tables 2 and 3),
//! driven through the `coordinator simulate` binary as a user would.

#[path = "runtime_support/mod.rs"]
mod support;

use std::path::Path;
use std::process::Command;

use support::{repo, report, CASE1, CASE2};

fn simulate(config: &str, out: &Path) -> String {
    let output = Command::new(env!("CARGO_BIN_EXE_coordinator"))
        .args(["simulate", "--scenario", "all", "--out"])
        .arg(out)
        .arg(repo().join("configs").join(config))
        .output()
        .expect("running coordinator simulate");
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    assert!(
        output.status.success(),
        "simulate {config} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    stdout
}

fn check_rows(out: &Path, rows: &[&str], leader_tol: f64, follower_tol: f64, steps: usize) {
    for row in rows {
        let r = report(out, row);
        assert_eq!(r.scenario, *row);
        assert_eq!(r.mode, "in-process");
        assert_eq!(r.steps, steps);
        assert!(
            r.final_leader_error < leader_tol,
            "{row}: final leader error {} ≥ {leader_tol}",
            r.final_leader_error
        );
        assert!(
            r.final_follower_error < follower_tol,
            "{row}: final follower error {} ≥ {follower_tol}",
            r.final_follower_error
        );
        assert!(
            r.initial_error.leader > 1.0,
            "{row}: the run must start away from the targets"
        );
        for a in &r.agents {
            assert!(a.events > 0, "{row}: agent {} never triggered", a.id);
            let gap = a
                .min_inter_event_s
                .expect("events imply an inter-event time");
            assert!(
                gap > 0.0,
                "{row}: agent {} has a zero inter-event time",
                a.id
            );
            assert!(
                a.paper_events.is_some(),
                "{row}: agent {} lacks the paper's count",
                a.id
            );
            assert_eq!(a.event_rate, a.events as f64 / steps as f64);
        }
        let trace = std::fs::read_to_string(out.join(row).join("trace.csv")).expect("trace.csv");
        assert_eq!(
            trace.lines().count(),
            steps + 2,
            "{row}: header + N + 1 rows"
        );
        let events = std::fs::read_to_string(out.join(row).join("events.csv")).expect("events.csv");
        assert_eq!(events.lines().count() as u64, 1 + r.total_events());
    }
}

#[test]
fn case1_all_six_rows_converge() {
    let dir = tempfile::tempdir().unwrap();
    let stdout = simulate("case1-state.toml", dir.path());
    for row in CASE1 {
        assert!(
            stdout.contains(&format!("scenario {row} (in-process")),
            "{stdout}"
        );
    }
    assert!(
        stdout.contains("paper"),
        "the table shows the paper's counts:\n{stdout}"
    );
    check_rows(dir.path(), &CASE1, 5e-3, 1e-2, 1000);
}

#[test]
fn case2_all_six_rows_converge() {
    let dir = tempfile::tempdir().unwrap();
    simulate("case2-output.toml", dir.path());
    check_rows(dir.path(), &CASE2, 1e-3, 0.1, 2500);
}

#[test]
fn leader_event_rates_are_near_the_papers() {
    // Orientation from the issue: a faithful implementation gives leaders about
    // 2–3 % of the steps in Case 1 and 1–1.5 % in Case 2. Far outside, a bug.
    let dir = tempfile::tempdir().unwrap();
    simulate("case1-state.toml", dir.path());
    for row in CASE1 {
        for a in report(dir.path(), row)
            .agents
            .iter()
            .filter(|a| a.role == design::config::Role::Leader)
        {
            assert!(
                (0.01..0.05).contains(&a.event_rate),
                "case 1 {row}: leader {} rate {}",
                a.id,
                a.event_rate
            );
        }
    }
}

#[test]
fn two_runs_give_the_same_bits() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    for dir in [&a, &b] {
        let out = Command::new(env!("CARGO_BIN_EXE_coordinator"))
            .args(["simulate", "--quiet", "--scenario", "shear", "--out"])
            .arg(dir.path())
            .arg(repo().join("configs/case1-state.toml"))
            .output()
            .unwrap();
        assert!(out.status.success());
    }
    let (ra, rb) = (report(a.path(), "shear"), report(b.path(), "shear"));
    assert_eq!(ra.agents, rb.agents);
    let ta = std::fs::read(a.path().join("shear/trace.csv")).unwrap();
    let tb = std::fs::read(b.path().join("shear/trace.csv")).unwrap();
    assert!(ta == tb, "traces differ");
}

#[test]
fn a_maneuver_switches_targets_and_converges_to_the_last() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_coordinator"))
        .args(["simulate", "--quiet", "--scenario", "tour", "--out"])
        .arg(dir.path())
        .arg(repo().join("configs/case1-state.toml"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r = report(dir.path(), "tour");
    assert_eq!(r.steps, 3000);
    assert!(r.final_leader_error < 5e-3, "{}", r.final_leader_error);
    assert!(r.final_follower_error < 1e-2, "{}", r.final_follower_error);
    // Every leader broadcasts at each target switch (instants 1000 and 2000).
    let events = std::fs::read_to_string(dir.path().join("tour/events.csv")).unwrap();
    for leader in 1..=4 {
        for k in [1000, 2000] {
            assert!(
                events
                    .lines()
                    .any(|l| l.starts_with(&format!("{leader},{k},"))),
                "leader {leader} at {k}"
            );
        }
    }
}

#[test]
fn the_control_core_depends_on_neither_zenoh_nor_tokio() {
    // ARCHITECTURE.md's first invariant, checked on the real dependency graph.
    let out = Command::new(env!("CARGO"))
        .args([
            "tree",
            "-p",
            "control",
            "-e",
            "normal",
            "--prefix",
            "none",
            "--offline",
        ])
        .current_dir(repo())
        .output()
        .expect("cargo tree");
    let tree = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        tree.contains("nalgebra"),
        "the tree lists control's dependencies:\n{tree}"
    );
    for banned in ["zenoh", "tokio", "async-std", "mio"] {
        assert!(
            !tree.lines().any(|l| l.starts_with(&format!("{banned} "))),
            "control depends on {banned}:\n{tree}"
        );
    }
}
