//! A stock `zenohd` 1.10 router in the middle (issue 10, item 3): `run --connect`
//! and `host --connect` work against it instead of the embedded router, and a user's
//! own zenoh tool on that router (here `monitor --connect`, started before the run)
//! sees the traffic from the first sample.
//!
//! `zenohd` is found as `$ZENOHD`, `target/tools/bin/zenohd` (where `.ci/run`
//! installs it) or on PATH; if it is nowhere, this test installs it there itself
//! (`cargo install zenohd --version 1.10.2 --locked --root target/tools`, minutes).

mod runtime_support;

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use runtime_support::hosts::HostDaemon;
use runtime_support::*;

const ZENOHD_VERSION: &str = "1.10.2";

fn zenohd_binary() -> PathBuf {
    if let Some(p) = std::env::var_os("ZENOHD") {
        return PathBuf::from(p);
    }
    let tools = repo().join("target").join("tools");
    let local = tools.join("bin").join("zenohd");
    if local.is_file() {
        return local;
    }
    if let Some(path) = std::env::var_os("PATH") {
        for dir in std::env::split_paths(&path) {
            if dir.join("zenohd").is_file() {
                return dir.join("zenohd");
            }
        }
    }
    eprintln!(
        "zenohd not found: installing zenohd {ZENOHD_VERSION} into {}",
        tools.display()
    );
    let status = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args([
            "install",
            "zenohd",
            "--version",
            ZENOHD_VERSION,
            "--locked",
            "--root",
        ])
        .arg(&tools)
        .status()
        .expect("running cargo install zenohd");
    assert!(
        status.success() && local.is_file(),
        "installing zenohd failed"
    );
    local
}

/// A running `zenohd`, killed on drop.
struct Zenohd {
    child: Child,
    log: PathBuf,
}

impl Drop for Zenohd {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Zenohd {
    /// Starts it on a port the system picks and reads the endpoint from its log.
    fn start(dir: &std::path::Path) -> (Zenohd, String) {
        let log = dir.join("zenohd.log");
        let file = std::fs::File::create(&log).expect("zenohd log");
        let child = Command::new(zenohd_binary())
            .args(["-l", "tcp/127.0.0.1:0", "--no-multicast-scouting"])
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(file.try_clone().expect("log"))
            .stderr(file)
            .spawn()
            .expect("starting zenohd");
        let z = Zenohd { child, log };
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            let text = read(&z.log);
            let at = text
                .split("Zenoh can be reached at: ")
                .nth(1)
                .and_then(|r| {
                    r.split(|c: char| c.is_whitespace() || c == '\u{1b}' || c == ',')
                        .next()
                });
            if let Some(ep) = at.filter(|e| e.starts_with("tcp/") && !e.ends_with(":0")) {
                return (z, ep.to_owned());
            }
            assert!(
                Instant::now() < deadline,
                "zenohd printed no endpoint:\n{text}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

#[test]
fn a_run_through_zenohd_is_seen_by_a_monitor_from_the_first_sample() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let (_zenohd, endpoint) = Zenohd::start(tmp.path());
    let cfg = config("case1-state.toml");
    let cfg_s = cfg.to_string_lossy().into_owned();
    simulate(&cfg, "nominal", &tmp.path().join("sim"));
    // The user's tool is on the router before the run begins.
    let run_id = format!("zd{}", std::process::id());
    let mut monitor = Command::new(bin())
        .args([
            "monitor",
            "--json",
            "--interval-ms",
            "100",
            "--connect",
            &endpoint,
        ])
        .args(["--run", &run_id, "--attach-timeout-s", "60"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting the monitor");
    let out = tmp.path().join("run");
    let args = [
        "run",
        &cfg_s,
        "--scenario",
        "nominal",
        "--connect",
        &endpoint,
        "--run-id",
        &run_id,
    ];
    let f = run_ok(&args, &out, Duration::from_secs(120));
    assert!(
        f.stderr.contains(&format!("on the router at {endpoint}")),
        "{}",
        f.stderr
    );
    let deadline = Instant::now() + Duration::from_secs(20);
    while monitor.try_wait().expect("polling the monitor").is_none() {
        if Instant::now() > deadline {
            let _ = monitor.kill();
            panic!("the monitor did not end after the run");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let output = monitor.wait_with_output().expect("monitor output");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let seen: serde_json::Value =
        serde_json::from_str(stdout.lines().last().expect("a JSON line")).expect("JSON");
    let sim = report(&tmp.path().join("sim"), "nominal");
    let run = report(&out, "nominal");
    let agents = seen["agents"].as_array().expect("agents");
    assert_eq!(agents.len(), run.agents.len());
    for ((m, r), s) in agents.iter().zip(&run.agents).zip(&sim.agents) {
        assert_eq!(r.events, s.events, "agent {}: run vs simulate", r.id);
        assert_eq!(r.final_state, s.final_state, "agent {}", r.id);
        let w = r.wire.as_ref().expect("wire figures");
        assert_eq!(w.events_counted, r.events, "agent {}", r.id);
        // Every sample, the initial broadcast included, reached the monitor.
        assert_eq!(
            m["samples_seen"].as_u64(),
            Some(r.events + 1),
            "agent {}: {m}",
            r.id
        );
    }
}

#[test]
fn a_host_daemon_joins_through_zenohd() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let (_zenohd, endpoint) = Zenohd::start(tmp.path());
    let host = HostDaemon::start(None, "gamma", &endpoint, &tmp.path().join("hosts"));
    let cfg = config("case1-state.toml");
    let cfg_s = cfg.to_string_lossy().into_owned();
    simulate(&cfg, "nominal", &tmp.path().join("sim"));
    let out = tmp.path().join("run");
    let args = [
        "run",
        &cfg_s,
        "--scenario",
        "nominal",
        "--connect",
        &endpoint,
        "--hosts",
        "local,gamma",
    ];
    let mut c = Coordinator::start(&args, &out);
    let f = c.wait(Duration::from_secs(120));
    assert!(f.status.success(), "{}\nhost:\n{}", f.stderr, host.log());
    let sim = report(&tmp.path().join("sim"), "nominal");
    let run = report(&out, "nominal");
    for (r, s) in run.agents.iter().zip(&sim.agents) {
        assert_eq!(r.events, s.events, "agent {}", r.id);
        assert_eq!(r.final_state, s.final_state, "agent {}", r.id);
        let w = r.wire.as_ref().expect("wire figures");
        let want = if r.id % 2 == 1 { "local" } else { "gamma" };
        assert_eq!(w.host.as_deref(), Some(want), "agent {}", r.id);
    }
}
