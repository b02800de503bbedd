//! `coordinator monitor` against a real swarm: attached to a running real-time run
//! over Zenoh, its final counts equal the coordinator's report.

#[path = "runtime_support/mod.rs"]
mod support;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use support::*;

#[test]
fn monitor_counts_end_equal_to_the_report() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("run");
    let cfg = config("case1-state.toml");
    let cfg_s = cfg.to_string_lossy().into_owned();
    let mut coord = Coordinator::start(
        &[
            "run",
            &cfg_s,
            "--scenario",
            "nominal",
            "--mode",
            "realtime",
            "--speedup",
            "2",
        ],
        &out,
    );
    // Attach once the agents are spawned: the monitor finds the endpoint in run.json.
    let info = coord.wait_state("spawned", Duration::from_secs(30));
    let run_id = info["run_id"].as_str().expect("run id").to_owned();
    let monitor = Command::new(bin())
        .args(["monitor", "--json", "--interval-ms", "100", "--out"])
        .arg(&out)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting the monitor");
    let finished = coord.wait(Duration::from_secs(60));
    assert!(
        finished.status.success(),
        "run failed:\n{}",
        finished.stderr
    );
    // The monitor exits by itself once the coordinator's token is gone.
    let deadline = Instant::now() + Duration::from_secs(15);
    let mut monitor = monitor;
    loop {
        if monitor.try_wait().expect("polling the monitor").is_some() {
            break;
        }
        if Instant::now() > deadline {
            let _ = monitor.kill();
            panic!("the monitor did not exit after the run ended");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let output = monitor.wait_with_output().expect("monitor output");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "monitor failed: {stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let line = stdout.lines().last().expect("a final JSON line");
    let seen: serde_json::Value = serde_json::from_str(line).expect("final JSON");
    assert_eq!(seen["run"], run_id.as_str());
    let report = report(&out, "nominal");
    let agents = seen["agents"].as_array().expect("agents");
    assert_eq!(agents.len(), report.agents.len(), "{line}");
    for (m, r) in agents.iter().zip(&report.agents) {
        let wire = r.wire.as_ref().expect("run reports carry wire figures");
        assert_eq!(m["id"].as_u64(), Some(r.id as u64));
        assert_eq!(
            m["events"].as_u64(),
            Some(wire.events_counted),
            "agent {}: monitor {} vs report {}",
            r.id,
            m["events"],
            wire.events_counted
        );
        assert!(
            m["samples_seen"].as_u64().unwrap_or(0) > 0,
            "agent {} seen",
            r.id
        );
    }
}

#[test]
fn monitor_without_a_swarm_says_so() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = Command::new(bin())
        .args(["monitor", "--out"])
        .arg(tmp.path())
        .output()
        .expect("running the monitor");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("no running swarm found"), "{stderr}");
}
