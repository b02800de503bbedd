//! Crash, restart and late join (issue 8, item 3), with real processes on loopback:
//! an agent killed with SIGKILL mid-run under `--restart on-failure` is restarted
//! once for the same id, resumes from its last published sample, the run exits 0,
//! every agent's events on the wire equal its own count, and the final errors are
//! within 2× of an undisturbed run — in lockstep (the swarm waits for it) and in real
//! time (the others carry on with the samples they hold). Without the flag the run
//! fails fast (`failures.rs`).

mod runtime_support;

use std::path::Path;
use std::time::{Duration, Instant};

use runtime_support::*;

/// Waits until agent `id`'s trace file has grown past its first buffered write
/// (8 KiB: some tens of instants in), so the kill lands mid-run.
fn wait_mid_run(run_dir: &Path, id: usize, limit: Duration) {
    let path = run_dir
        .join("nominal")
        .join("trace")
        .join(format!("agent-{id}.csv"));
    let deadline = Instant::now() + limit;
    loop {
        if std::fs::metadata(&path).is_ok_and(|m| m.len() > 8192) {
            return;
        }
        assert!(
            Instant::now() < deadline,
            "{} did not grow within {limit:?}",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn killed_and_restarted(mode: &str, duration: f64, speedup: &str) {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = with_duration("case1-state.toml", duration, tmp.path());
    let cfg_s = cfg.to_string_lossy().into_owned();
    let (sim, run) = (tmp.path().join("sim"), tmp.path().join("run"));
    simulate(&cfg, "nominal", &sim);
    let victim = 7;
    let mut c = Coordinator::start(
        &[
            "run",
            &cfg_s,
            "--scenario",
            "nominal",
            "--mode",
            mode,
            "--speedup",
            speedup,
            "--restart",
            "on-failure",
        ],
        &run,
    );
    let info = c.wait_state("running", Duration::from_secs(20));
    let pids = agent_pids(&info);
    wait_mid_run(&run, victim, Duration::from_secs(30));
    send_signal(pids[victim - 1], libc::SIGKILL);
    let f = c.wait(Duration::from_secs(90));
    assert!(
        f.status.success(),
        "the run must survive the kill ({}):\n{}",
        f.status,
        f.stderr
    );
    assert!(f.stderr.contains("restarted as pid"), "{}", f.stderr);

    let reference = report(&sim, "nominal");
    let r = report(&run, "nominal");
    for a in &r.agents {
        let w = a.wire.as_ref().expect("wire figures");
        let want = u32::from(a.id == victim);
        assert_eq!(w.restarts, want, "agent {} restarts", a.id);
        assert_eq!(w.rejoin_ms.len() as u32, want);
        assert_eq!(
            w.events_counted, w.events_reported,
            "agent {}: events on the wire vs its own count",
            a.id
        );
        if a.id == victim {
            assert_ne!(w.pid, pids[victim - 1], "a new process");
            assert!(
                w.rejoin_ms[0] < 10_000.0,
                "rejoined in {} ms",
                w.rejoin_ms[0]
            );
        }
    }
    // The formation re-converges: within 2× of the undisturbed run (with a floor of
    // 1e-3 for errors that the reference drives to almost nothing).
    for (got, undisturbed, what) in [
        (r.final_leader_error, reference.final_leader_error, "leader"),
        (
            r.final_follower_error,
            reference.final_follower_error,
            "follower",
        ),
    ] {
        assert!(
            got <= 2.0 * undisturbed.max(1e-3),
            "{mode}: {what} error {got:.3e} vs {undisturbed:.3e} undisturbed"
        );
    }
    let trace = run.join("nominal").join("trace");
    assert!(trace
        .join(format!("agent-{victim}.before-restart-1.csv"))
        .exists());
    assert!(trace.join(format!("agent-{victim}.csv")).exists());
    // No process outlives the run, the replacement included.
    let mut all = pids.clone();
    all.extend(
        r.agents
            .iter()
            .filter_map(|a| a.wire.as_ref().map(|w| w.pid)),
    );
    wait_gone(&all, Duration::from_secs(5));
    eprintln!(
        "{mode}: restarted agent {victim} in {:.1} ms; errors {:.2e} / {:.2e} (undisturbed {:.2e} / {:.2e})",
        r.agents[victim - 1].wire.as_ref().unwrap().rejoin_ms[0],
        r.final_leader_error,
        r.final_follower_error,
        reference.final_leader_error,
        reference.final_follower_error
    );
}

#[test]
fn a_killed_agent_is_restarted_in_lockstep() {
    killed_and_restarted("lockstep", 20.0, "1");
}

#[test]
fn a_killed_agent_is_restarted_in_real_time() {
    killed_and_restarted("realtime", 10.0, "4");
}
