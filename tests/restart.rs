//! Crash, restart and late join (issue 8, item 3), with real processes on loopback:
//! an agent killed with SIGKILL mid-run under `--restart on-failure` is restarted
//! once for the same id, resumes from its last published sample, the run exits 0,
//! every agent's events on the wire equal its own count, and the final errors are
//! within 2× of an undisturbed run — in lockstep (the swarm waits for it) and in real
//! time (the others carry on with the samples they hold). Without the flag the run
//! fails fast (`failures.rs`). While it runs, `run.json` names the replacement's pid
//! and incarnation; after it, the victim's trace is whole again (its pieces
//! stitched): `trace.csv` covers every instant of the run for every agent, and the
//! figures are written as for an undisturbed run.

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

/// Polls `run.json` until agent `id`'s pid is no longer `old`; returns run.json then.
fn wait_new_pid(out: &Path, id: usize, old: u32, limit: Duration) -> serde_json::Value {
    let deadline = Instant::now() + limit;
    loop {
        // Written whole then renamed: every read parses.
        if let Ok(text) = std::fs::read_to_string(out.join("run.json")) {
            let v: serde_json::Value = serde_json::from_str(&text)
                .unwrap_or_else(|e| panic!("run.json half written? {e}: {text}"));
            if agent_pids(&v)[id - 1] != old {
                return v;
            }
        }
        assert!(
            Instant::now() < deadline,
            "run.json still names pid {old} for agent {id} after {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// `pid`'s parent and its command line's arguments.
fn parent_and_args(pid: u32) -> (u32, Vec<String>) {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).expect("its stat");
    let ppid = stat
        .rsplit_once(')')
        .and_then(|(_, rest)| rest.split_whitespace().nth(1))
        .and_then(|p| p.parse().ok())
        .expect("a parent pid");
    let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).expect("its cmdline");
    let args = cmdline
        .split(|&b| b == 0)
        .map(|a| String::from_utf8_lossy(a).into_owned())
        .collect();
    (ppid, args)
}

/// The value after `flag` in `args`.
fn flag<'a>(args: &'a [String], flag: &str) -> Option<&'a str> {
    let i = args.iter().position(|a| a == flag)?;
    args.get(i + 1).map(String::as_str)
}

/// Every agent's stitched trace covers every instant 0..=steps (traced every
/// instant), increasing; so does `trace.csv`.
fn check_whole_traces(dir: &Path, n: usize, steps: u64) {
    let instants = |path: &Path| -> Vec<u64> {
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
        text.lines()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .next()
                    .and_then(|k| k.parse().ok())
                    .unwrap_or_else(|| panic!("{}: a row without its instant: {l}", path.display()))
            })
            .collect()
    };
    let merged = dir.join("trace.csv");
    assert!(merged.exists(), "no trace.csv after a restart");
    let ks = instants(&merged);
    let want: Vec<u64> = (0..=steps).collect();
    assert_eq!(
        ks, want,
        "trace.csv: every instant of the run, once, in order"
    );
    for id in 1..=n {
        let path = dir.join("trace").join(format!("agent-{id}.csv"));
        assert_eq!(instants(&path), want, "{}", path.display());
    }
    let header = std::fs::read_to_string(&merged).expect("trace.csv");
    let header = header.lines().next().expect("a header");
    assert!(header.contains(&format!("a{n}.")), "{header}");
}

/// Every figure (and the summary) an undisturbed `simulate` of the plan wrote in
/// `reference` is in `dir` too.
fn check_figures(dir: &Path, reference: &Path) {
    let mut n = 0;
    for entry in std::fs::read_dir(reference).expect("the reference's directory") {
        let path = entry.expect("an entry").path();
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if ["png", "svg", "md"].contains(&ext) {
            let name = path.file_name().expect("a name");
            assert!(dir.join(name).is_file(), "no {name:?} after a restart");
            n += 1;
        }
    }
    assert!(n >= 10, "the reference wrote only {n} figures");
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
    // run.json names the replacement as soon as it is spawned: a live child of the
    // coordinator, agent `victim` of this run, its first restart.
    let info = wait_new_pid(&run, victim, pids[victim - 1], Duration::from_secs(30));
    let new_pid = agent_pids(&info)[victim - 1];
    assert_eq!(info["agent_incarnations"][victim - 1], 1, "{info}");
    assert_eq!(info["agent_incarnations"][0], 0, "{info}");
    assert!(
        alive(new_pid),
        "the new pid {new_pid} is not a live process"
    );
    let (ppid, args) = parent_and_args(new_pid);
    assert_eq!(
        ppid,
        c.pid(),
        "pid {new_pid} is not the coordinator's child: {args:?}"
    );
    let victim_s = victim.to_string();
    assert_eq!(flag(&args, "--id"), Some(victim_s.as_str()), "{args:?}");
    assert_eq!(flag(&args, "--run"), info["run_id"].as_str(), "{args:?}");
    assert!(run
        .join("nominal")
        .join("logs")
        .join(format!("agent-{victim}.restart-1.log"))
        .exists());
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
            assert_eq!(w.pid, new_pid, "the pid run.json named");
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
    assert!(trace
        .join(format!("agent-{victim}.after-restart-1.csv"))
        .exists());
    check_whole_traces(&run.join("nominal"), r.agents.len(), r.steps as u64);
    check_figures(&run.join("nominal"), &sim.join("nominal"));
    // Written at the end, run.json still names the replacement.
    let end: serde_json::Value =
        serde_json::from_str(&read(&run.join("run.json"))).expect("run.json");
    assert_eq!(agent_pids(&end)[victim - 1], new_pid);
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
