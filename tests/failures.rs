//! How the runtime fails (issue 3), with real processes on loopback: a killed or
//! stopped agent stops the run within 2 s with a message naming it and leaves no
//! process; a killed coordinator leaves no agent after 2 s; SIGTERM stops the swarm
//! in order (and kills a stopped agent too); an agent whose parent is already gone
//! stops at once; a config error fails before any process or socket exists; an agent
//! that exits with an error is quoted from its log.
//!
//! Ports are chosen at run time, every wait has a deadline, and the swarms run one at
//! a time (`runtime_support::serial`).

mod runtime_support;

use std::path::Path;
use std::time::{Duration, Instant};

use runtime_support::*;

/// Starts a long run and waits until it is under way.
fn long_run(tmp: &Path, mode: &str) -> (Coordinator, Vec<u32>) {
    let cfg = with_duration("case2-output.toml", 100.0, tmp);
    let cfg_s = cfg.to_string_lossy().into_owned();
    let mut c = Coordinator::start(
        &[
            "run",
            &cfg_s,
            "--scenario",
            "nominal",
            "--mode",
            mode,
            "--speedup",
            "5",
        ],
        &tmp.join("run"),
    );
    let info = c.wait_state("running", Duration::from_secs(20));
    let pids = agent_pids(&info);
    assert_eq!(pids.len(), 7);
    assert!(pids.iter().all(|&p| alive(p)));
    (c, pids)
}

fn kill_agent_mid_run(mode: &str) {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let (mut c, pids) = long_run(tmp.path(), mode);
    let victim = pids[4];
    let t = Instant::now();
    send_signal(victim, libc::SIGKILL);
    let f = c.wait(Duration::from_secs(10));
    let took = t.elapsed();
    assert!(!f.status.success(), "the coordinator must fail");
    let want = format!("agent 5 (pid {victim}) died mid-run: killed by signal 9 (SIGKILL)");
    assert!(
        f.stderr.contains(&want),
        "stderr lacks {want:?}:\n{}",
        f.stderr
    );
    assert!(
        took < Duration::from_secs(2),
        "{mode}: the coordinator took {took:?}"
    );
    let left: Vec<u32> = pids.iter().copied().filter(|&p| alive(p)).collect();
    assert!(left.is_empty(), "agents left behind: {left:?}");
    eprintln!("{mode}: agent 5 killed, coordinator out in {took:?}");
}

#[test]
fn sigkill_of_an_agent_stops_a_lockstep_run() {
    kill_agent_mid_run("lockstep");
}

#[test]
fn sigkill_of_an_agent_stops_a_realtime_run() {
    kill_agent_mid_run("realtime");
}

#[test]
fn a_stopped_agent_is_reported_hung() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let (mut c, pids) = long_run(tmp.path(), "lockstep");
    let victim = pids[2];
    let t = Instant::now();
    send_signal(victim, libc::SIGSTOP);
    let f = c.wait(Duration::from_secs(10));
    let took = t.elapsed();
    assert!(!f.status.success());
    let want = format!("agent 3 (pid {victim}) hung: no StepDone");
    assert!(
        f.stderr.contains(&want),
        "stderr lacks {want:?}:\n{}",
        f.stderr
    );
    assert!(took < Duration::from_secs(2), "took {took:?}");
    let left: Vec<u32> = pids.iter().copied().filter(|&p| alive(p)).collect();
    assert!(left.is_empty(), "agents left behind: {left:?}");
}

#[test]
fn sigkill_of_the_coordinator_ends_every_agent() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    for mode in ["lockstep", "realtime"] {
        let dir = tmp.path().join(mode);
        std::fs::create_dir_all(&dir).expect("dir");
        let (mut c, pids) = long_run(&dir, mode);
        send_signal(c.pid(), libc::SIGKILL);
        let f = c.wait(Duration::from_secs(5));
        assert!(!f.status.success());
        let took = wait_gone(&pids, Duration::from_secs(2));
        eprintln!("{mode}: every agent gone {took:?} after the coordinator's SIGKILL");
    }
}

/// A stopped agent cannot notice its parent's death by itself; the kernel ends it,
/// twice over: the agent asked for PR_SET_PDEATHSIG first thing, and it leads a
/// process group of its own, which the death orphans (SIGHUP, then SIGCONT, to a
/// stopped member). Checked: the test passes with the second alone (no prctl).
#[test]
fn a_stopped_agent_dies_with_its_killed_coordinator() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let (mut c, pids) = long_run(tmp.path(), "lockstep");
    send_signal(pids[1], libc::SIGSTOP);
    send_signal(c.pid(), libc::SIGKILL);
    let f = c.wait(Duration::from_secs(5));
    assert!(!f.status.success());
    let took = wait_gone(&pids, Duration::from_secs(2));
    eprintln!("every agent gone {took:?} after the coordinator's SIGKILL, the stopped one too");
}

/// An agent started with `--exit-with-parent --parent-pid P` whose parent is not P
/// (P died during the spawn) stops at once, before it opens any session.
#[test]
fn an_agent_whose_parent_is_already_another_stops_at_once() {
    let not_parent = std::process::id().wrapping_add(1).to_string();
    let tmp = tempfile::tempdir().expect("tempdir");
    let t = Instant::now();
    fails_with(
        &[
            "agent",
            "--id",
            "1",
            "--run",
            "r",
            "--connect",
            "tcp/127.0.0.1:9",
            "--exit-with-parent",
            "--parent-pid",
            &not_parent,
        ],
        tmp.path(),
        1,
        &["agent 1: error: the parent process is gone"],
    );
    assert!(
        t.elapsed() < Duration::from_secs(5),
        "took {:?}",
        t.elapsed()
    );
}

#[test]
fn sigterm_of_the_coordinator_stops_in_order() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let (mut c, pids) = long_run(tmp.path(), "lockstep");
    send_signal(c.pid(), libc::SIGTERM);
    let f = c.wait(Duration::from_secs(5));
    assert!(!f.status.success());
    assert!(f.stderr.contains("interrupted by SIGTERM"), "{}", f.stderr);
    let left: Vec<u32> = pids.iter().copied().filter(|&p| alive(p)).collect();
    assert!(left.is_empty(), "agents left behind: {left:?}");
}

#[test]
fn config_errors_fail_before_any_process() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = config("case1-state.toml");
    let cfg_s = cfg.to_string_lossy().into_owned();
    for (args, needle) in [
        (vec!["run", &cfg_s, "--scenario", "no-such"], "no-such"),
        (
            vec!["run", "/nonexistent/swarm.toml"],
            "/nonexistent/swarm.toml",
        ),
        (vec!["run", &cfg_s, "--speedup", "0"], "--speedup"),
    ] {
        let out = tmp.path().join("out");
        let mut c = Coordinator::start(&args, &out);
        let f = c.wait(Duration::from_secs(10));
        assert!(!f.status.success(), "{args:?} must fail");
        assert!(f.stderr.contains(needle), "{args:?}: {}", f.stderr);
        assert!(
            !f.stderr.contains("listening"),
            "{args:?} opened the router: {}",
            f.stderr
        );
        assert!(!out.join("run.json").exists(), "{args:?} started a run");
    }
}

/// An agent that exits with an error it cannot report over Zenoh (here a program
/// that only prints it and exits 3): the failure names the agent and quotes the last
/// line of its log.
#[test]
fn an_agent_exiting_with_an_error_is_quoted_from_its_log() {
    use std::os::unix::fs::PermissionsExt;
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let script = tmp.path().join("broken-agent");
    std::fs::write(
        &script,
        "#!/bin/sh\necho 'starting' >&2\necho 'error: no slice for this agent (test)' >&2\nexit 3\n",
    )
    .expect("writing the script");
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    let cfg = config("case1-state.toml").to_string_lossy().into_owned();
    let mut c = Coordinator::start(
        &[
            "run",
            &cfg,
            "--scenario",
            "nominal",
            "--agent-bin",
            &script.to_string_lossy(),
        ],
        &tmp.path().join("run"),
    );
    let f = c.wait(Duration::from_secs(20));
    assert!(!f.status.success(), "the coordinator must fail");
    assert!(
        f.stderr
            .contains("exited with status 3; its log ends: error: no slice for this agent (test)"),
        "{}",
        f.stderr
    );
}
