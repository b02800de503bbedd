//! `coordinator chaos` (issue 22): a 30-second real-time run of Case 1 under seeded
//! kills, short stops, long stops and loss bursts passes every one of its own end
//! checks, and its `chaos.json` shows each kind injected and detected as it should be,
//! the counts exact, every burst's losses, and every process's memory sampled and
//! flat; a bad `--faults` entry is refused by name before anything runs; a run that
//! cannot survive its faults ends with a report and leaves nothing behind (its unix
//! socket included).
//!
//! No timing is asserted beyond the run's own deadlines (the hang timeout is a
//! generous 3 s for a loaded 2-core machine).

mod runtime_support;

use std::time::Duration;

use runtime_support::*;
use serde_json::Value;

#[test]
fn a_chaos_run_of_case1_loses_nothing() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("chaos");
    let cfg = config("case1-state.toml");
    let cfg = cfg.to_string_lossy();
    let f = run_ok(
        &[
            "chaos",
            &cfg,
            "--scenario",
            "nominal",
            "--seconds",
            "30",
            "--seed",
            "7",
            "--faults",
            "kill=6/min,stop=6/min,hang=3/min,loss=6/min",
            "--hang-timeout-ms",
            "3000",
            "--quiet",
        ],
        &out,
        Duration::from_secs(240),
    );
    eprintln!("{}", f.stdout);
    let text = read(&out.join("chaos.json"));
    let chaos: Value = serde_json::from_str(&text).expect("chaos.json parses");
    assert_eq!(chaos["passed"], true, "{text}");
    for c in chaos["checks"].as_array().expect("checks") {
        assert_eq!(c["ok"], true, "check {c}");
    }
    let faults = chaos["faults"].as_array().expect("faults");
    for kind in ["kill", "stop", "hang", "loss"] {
        let of_kind: Vec<&Value> = faults
            .iter()
            .filter(|f| f["kind"] == kind && !f["injected_s"].is_null())
            .collect();
        assert!(!of_kind.is_empty(), "no {kind} fault injected: {text}");
        for f in of_kind {
            if kind == "loss" {
                // In the model: no victim, nothing detects it, it lost samples.
                assert!(f["agent"].is_null() && f["detected_s"].is_null(), "{f}");
                let b = &f["burst"];
                let (samples, lost) = (b["samples"].as_u64().unwrap(), b["lost"].as_u64().unwrap());
                assert!(samples > 0 && lost > 0 && lost <= samples, "{f}");
                assert!(b["lost_by_burst"].as_u64().unwrap() <= lost, "{f}");
                assert!(b["to_instant"].as_u64() > b["from_instant"].as_u64(), "{f}");
            } else if kind == "stop" {
                // Survived: never detected, never restarted, continued.
                assert!(f["detected_s"].is_null(), "{f}");
                assert!(f["restarted_pid"].is_null(), "{f}");
                assert!(!f["continued_s"].is_null(), "{f}");
            } else {
                assert!(!f["detected_s"].is_null(), "{f}");
                assert!(!f["restarted_pid"].is_null(), "{f}");
                assert!(!f["back_s"].is_null(), "rejoined: {f}");
                let by = f["detected_by"].as_str().unwrap_or("");
                let want = if kind == "kill" {
                    "child exit"
                } else {
                    "hang timeout"
                };
                assert!(by.starts_with(want), "{kind} detected by {by:?}");
            }
        }
    }
    assert!(chaos["unplanned"].as_array().unwrap().is_empty(), "{text}");
    let names: Vec<&str> = chaos["checks"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|c| c["name"].as_str())
        .collect();
    for name in ["channel", "orphans", "leftovers", "memory", "memory-flat"] {
        assert!(names.contains(&name), "no {name} check: {names:?}");
    }
    // Memory sampled through the run: the coordinator and every agent, each agent's
    // first incarnation long enough to be judged unless a fault struck it early.
    let series = &chaos["memory"]["series"];
    let coordinator = &series["coordinator"];
    assert_eq!(coordinator["flat"], true, "{coordinator}");
    assert!(
        coordinator["samples"].as_u64().unwrap() >= 40,
        "{coordinator}"
    );
    let agents = series["agents"].as_array().expect("agents' series");
    assert_eq!(agents.len() as u64, chaos["agents"].as_u64().unwrap());
    let mut judged = 0;
    for a in agents {
        let lives = a["lives"].as_array().unwrap();
        assert!(!lives.is_empty(), "agent {} never sampled", a["id"]);
        for l in lives {
            assert!(l["first_kib"].as_u64().unwrap() > 0, "{l}");
            judged += (l["flat"] == true) as usize;
            assert_ne!(l["flat"], false, "{l}");
        }
    }
    assert!(
        judged >= agents.len() / 2,
        "{judged} series judged: {series}"
    );
    eprintln!("memory: {series}");
    // The killed agents' trace pieces kept their rows: the whole trace is stitched.
    assert!(
        out.join("nominal").join("trace.csv").exists(),
        "no stitched trace.csv"
    );
    let totals = &chaos["totals"];
    assert_eq!(totals["events_counted"], totals["events_reported"]);
    assert!(totals["events_counted"].as_u64().unwrap() > 0);
    // The run's own report agrees, agent by agent, over all lives.
    let r = report(&out, "nominal");
    let restarted: u32 = r
        .agents
        .iter()
        .map(|a| {
            let w = a.wire.as_ref().expect("wire figures");
            assert_eq!(w.events_counted, w.events_reported, "agent {}", a.id);
            w.restarts
        })
        .sum();
    let restarting = faults
        .iter()
        .filter(|f| !f["restarted_pid"].is_null())
        .count();
    assert_eq!(restarted as usize, restarting);
}

#[test]
fn bad_faults_are_refused_by_name() {
    let cfg = config("case1-state.toml");
    for (spec, want) in [
        ("kill=2/min,kil=1/min", "\"kil=1/min\""),
        ("kill=fast", "\"kill=fast\""),
        ("stop=0/min", "\"stop=0/min\""),
        ("hang,hang", "given twice"),
        ("link=1/min", "--hosts-netns"),
        ("host", "--hosts-netns"),
        ("loss=often", "\"loss=often\""),
    ] {
        let tmp = tempfile::tempdir().expect("tempdir");
        let out = std::process::Command::new(bin())
            .arg("chaos")
            .arg(&cfg)
            .args(["--faults", spec, "--out"])
            .arg(tmp.path())
            .output()
            .expect("running coordinator chaos");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{spec} was accepted");
        assert!(stderr.contains("--faults"), "{spec}: {stderr}");
        assert!(stderr.contains(want), "{spec}: {stderr}");
        assert!(
            !tmp.path().join("chaos.json").exists(),
            "{spec}: nothing runs"
        );
    }
}

/// With no restarts allowed, the first hang ends the run: a clear report (the run's
/// failure naming the agent, the fault detected by it), exit nonzero, nothing left.
#[test]
fn a_fault_the_run_cannot_survive_ends_it_with_a_report() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("chaos");
    let cfg = config("case1-state.toml");
    let socket = tmp.path().join("router.sock");
    let listen = format!("unixsock-stream/{}", socket.display());
    let mut c = Coordinator::start(
        &[
            "chaos",
            &cfg.to_string_lossy(),
            "--scenario",
            "nominal",
            "--seconds",
            "20",
            "--seed",
            "3",
            "--faults",
            "hang=10/min",
            "--max-restarts",
            "0",
            "--listen",
            &listen,
            "--quiet",
        ],
        &out,
    );
    let f = c.wait(Duration::from_secs(120));
    assert!(!f.status.success(), "{}", f.stdout);
    assert!(f.stderr.contains("check(s) failed: run"), "{}", f.stderr);
    let chaos: Value =
        serde_json::from_str(&read(&out.join("chaos.json"))).expect("chaos.json parses");
    assert_eq!(chaos["passed"], false);
    let err = chaos["run_error"].as_str().expect("the run's failure");
    assert!(err.contains("hung"), "{err}");
    let hang = &chaos["faults"][0];
    assert_eq!(hang["detected_by"], "the run's failure", "{hang}");
    for name in ["orphans", "leftovers"] {
        let c = chaos["checks"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == name)
            .expect("the check");
        assert_eq!(c["ok"], true, "{c}");
    }
    assert!(!socket.exists(), "the router's socket is gone");
    assert!(!tmp.path().join("router.sock.lock").exists());
}
