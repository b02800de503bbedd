//! Restarts over host daemons (issue 22): `--restart on-failure` with agents on
//! `coordinator host` daemons in network namespaces, as `tests/hosts.rs` builds them.
//!
//! - An agent SIGKILLed on its host, and one SIGSTOPped there past the hang timeout
//!   (killed by the host on the coordinator's order), are restarted on their host and
//!   resumed; the counts stay exact over their incarnations.
//! - A host daemon SIGKILLed mid-run takes its agents with it; started again (same
//!   name) it gets every one of them back, restarted and resumed, and the run ends
//!   well with exact counts.
//! - A host that stays down fails the run once `--host-back-ms` is over, naming
//!   the host and its agents, with nothing left running.
//!
//! Needs root (network namespaces), as CI has. One swarm at a time (`serial`).

mod runtime_support;

use std::path::Path;
use std::time::{Duration, Instant};

use runtime_support::hosts::{printed_endpoint, HostDaemon, Lan, COORDINATOR_IP};
use runtime_support::*;
use serde_json::Value;

const HOSTS: [&str; 2] = ["alpha", "beta"];

/// A swarm spread over alpha and beta, under way in real time with restarts.
struct Spread {
    c: Coordinator,
    hosts: Vec<HostDaemon>,
    endpoint: String,
    pids: Vec<u32>,
}

fn start(lan: &Lan, tmp: &Path, seconds: f64, extra: &[&str]) -> Spread {
    // Run at speedup 2: the file's duration is twice the wall time.
    let cfg = with_duration("case1-state.toml", 2.0 * seconds, tmp);
    let cfg_s = cfg.to_string_lossy().into_owned();
    let listen = format!("tcp/{COORDINATOR_IP}:0");
    let mut args = vec![
        "run",
        &cfg_s,
        "--scenario",
        "nominal",
        "--mode",
        "realtime",
        "--speedup",
        "2",
        "--restart",
        "on-failure",
        "--hang-timeout-ms",
        "2000",
        "--trace-every",
        "10",
        "--quiet",
        "--listen",
        &listen,
        "--hosts",
        "alpha,beta",
    ];
    args.extend_from_slice(extra);
    let out = tmp.join("run");
    let mut c = Coordinator::start_in(&lan.coordinator_ns(), &args, &out);
    let endpoint = printed_endpoint(&out.join("stderr.txt"), Duration::from_secs(20));
    let hosts = HOSTS
        .iter()
        .enumerate()
        .map(|(k, h)| {
            HostDaemon::start(Some(&lan.host_ns(k + 1)), h, &endpoint, &tmp.join("hosts"))
        })
        .collect();
    let info = c.wait_state("running", Duration::from_secs(30));
    let pids = agent_pids(&info);
    assert_eq!(pids.len(), 10);
    Spread {
        c,
        hosts,
        endpoint,
        pids,
    }
}

/// Polls run.json until agent `id` (1-based) is at incarnation `n` or later;
/// returns its pid then.
fn wait_incarnation(out: &Path, id: usize, n: u64, limit: Duration) -> u32 {
    let deadline = Instant::now() + limit;
    loop {
        if let Ok(text) = std::fs::read_to_string(out.join("run.json")) {
            if let Ok(v) = serde_json::from_str::<Value>(&text) {
                let inc = v["agent_incarnations"][id - 1].as_u64().unwrap_or(0);
                if inc >= n {
                    return v["agent_pids"][id - 1].as_u64().unwrap_or(0) as u32;
                }
            }
        }
        assert!(
            Instant::now() < deadline,
            "agent {id} not at incarnation {n} within {limit:?}:\n{}",
            read(&out.join("stderr.txt"))
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Polls agent `id`'s trace on host `host` (under `<tmp>/hosts/<host>/<run>/`) until
/// it holds `rows` rows: a process killed before its first row leaves no piece to
/// stitch (`engine/stitch.rs` needs instant 0).
fn wait_rows(tmp: &Path, host: &str, id: usize, rows: usize, limit: Duration) {
    let deadline = Instant::now() + limit;
    let dir = tmp.join("hosts").join(host);
    loop {
        let lines = std::fs::read_dir(&dir)
            .into_iter()
            .flatten()
            .flatten()
            .map(|run| read(&run.path().join("trace").join(format!("agent-{id}.csv"))))
            .map(|t| t.lines().count())
            .max()
            .unwrap_or(0);
        if lines > rows {
            return;
        }
        assert!(
            Instant::now() < deadline,
            "agent {id}'s trace on {host} has {lines} lines after {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn finish_ok(s: &mut Spread, limit: Duration) {
    let f = s.c.wait(limit);
    assert!(
        f.status.success(),
        "the run failed ({}):\nstderr:\n{}\nhost logs:\n{}",
        f.status,
        f.stderr,
        s.hosts
            .iter()
            .map(|h| h.log())
            .collect::<Vec<_>>()
            .join("\n---\n")
    );
}

/// Every agent's wire counts exact; `restarted` restarted exactly once.
fn exact(out: &Path, restarted: &[usize]) {
    let r = report(out, "nominal");
    for a in &r.agents {
        let w = a.wire.as_ref().expect("wire figures");
        assert_eq!(w.events_counted, w.events_reported, "agent {}", a.id);
        let want = u32::from(restarted.contains(&a.id));
        assert_eq!(w.restarts, want, "agent {}'s restarts", a.id);
    }
    assert!(r.final_follower_error < 0.05, "{}", r.final_follower_error);
    // The pieces came back from the hosts and were stitched whole.
    let dir = out.join("nominal");
    let listing = |d: &Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .map(|r| {
                r.flatten()
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    };
    assert!(
        dir.join("trace.csv").is_file(),
        "no trace.csv: {:?}, trace/: {:?}\nstderr:\n{}",
        listing(&dir),
        listing(&dir.join("trace")),
        read(&out.join("stderr.txt"))
    );
}

#[test]
fn remote_agents_killed_or_hung_are_restarted_on_their_host() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let lan = Lan::create(2);
    let mut s = start(&lan, tmp.path(), 20.0, &[]);
    let out = s.c.out.clone();
    // Agent 4 runs on beta, agent 3 on alpha (round-robin); both a few rows in.
    wait_rows(tmp.path(), "beta", 4, 5, Duration::from_secs(20));
    wait_rows(tmp.path(), "alpha", 3, 5, Duration::from_secs(20));
    send_signal(s.pids[3], libc::SIGKILL);
    let new4 = wait_incarnation(&out, 4, 1, Duration::from_secs(10));
    assert_ne!(new4, s.pids[3]);
    send_signal(s.pids[2], libc::SIGSTOP);
    let new3 = wait_incarnation(&out, 3, 1, Duration::from_secs(10));
    assert_ne!(new3, s.pids[2]);
    wait_gone(&[s.pids[2], s.pids[3]], Duration::from_secs(5));
    finish_ok(&mut s, Duration::from_secs(60));
    exact(&out, &[3, 4]);
    assert!(
        s.hosts[0].log().contains("restarted agents 3"),
        "{}",
        s.hosts[0].log()
    );
    assert!(
        s.hosts[1].log().contains("restarted agents 4"),
        "{}",
        s.hosts[1].log()
    );
}

#[test]
fn a_host_killed_and_started_again_gets_its_agents_back() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let lan = Lan::create(2);
    let mut s = start(&lan, tmp.path(), 24.0, &["--host-back-ms", "20000"]);
    let out = s.c.out.clone();
    for id in (2..=10).step_by(2) {
        wait_rows(tmp.path(), "beta", id, 5, Duration::from_secs(20));
    }
    send_signal(s.hosts[1].pid(), libc::SIGKILL);
    let beta: Vec<u32> = (2..=10).step_by(2).map(|id| s.pids[id - 1]).collect();
    // Its agents die with it (PR_SET_PDEATHSIG).
    let took = wait_gone(&beta, Duration::from_secs(5));
    assert!(
        took < Duration::from_secs(2),
        "beta's agents lingered {took:?}"
    );
    let again = HostDaemon::start(
        Some(&lan.host_ns(2)),
        "beta",
        &s.endpoint,
        &tmp.path().join("hosts"),
    );
    s.hosts[1] = again;
    for id in (2..=10).step_by(2) {
        let pid = wait_incarnation(&out, id, 1, Duration::from_secs(20));
        assert!(!beta.contains(&pid), "agent {id}");
    }
    finish_ok(&mut s, Duration::from_secs(60));
    exact(&out, &[2, 4, 6, 8, 10]);
    assert!(
        s.hosts[1].log().contains("took the run up again"),
        "{}",
        s.hosts[1].log()
    );
}

#[test]
fn a_host_that_stays_down_fails_the_run_naming_it() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let lan = Lan::create(2);
    let mut s = start(&lan, tmp.path(), 40.0, &["--host-back-ms", "5000"]);
    let killed = Instant::now();
    send_signal(s.hosts[1].pid(), libc::SIGKILL);
    let f = s.c.wait(Duration::from_secs(20));
    let took = killed.elapsed();
    assert!(!f.status.success(), "the run must fail");
    assert!(took < Duration::from_secs(15), "it took {took:?} to fail");
    for want in [
        "host beta was lost mid-run",
        "agents 2, 4, 6, 8, 10",
        "did not come back within 5000 ms",
    ] {
        assert!(f.stderr.contains(want), "no {want:?} in:\n{}", f.stderr);
    }
    wait_gone(&s.pids, Duration::from_secs(5));
}
