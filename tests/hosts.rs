//! A swarm over several machines, tested on one (issue 10): network namespaces the
//! test makes itself (removed at the end, also on failure) joined by veth pairs on a
//! bridge, the coordinator in one, a host daemon (`coordinator host`) in each of the
//! others, each with its own router joined to the coordinator's over the veths.
//!
//! - Case 1 in lockstep spread over two hosts gives exactly the events and final
//!   states of the single-host run, with the counts on the wire exact.
//! - In real time across the namespaces, with user/password authentication on every
//!   router, the report gives the sample latency per host pair (all four pairs).
//! - A coordinator killed mid-run leaves no agent on its hosts, and the hosts serve on;
//!   a host killed mid-run fails the run with a message naming it and its agents.
//!
//! Needs root (network namespaces), as CI has. One swarm at a time (`serial`).

mod runtime_support;

use std::path::Path;
use std::time::Duration;

use runtime_support::hosts::{printed_endpoint, HostDaemon, Lan, COORDINATOR_IP};
use runtime_support::*;

const HOSTS: [&str; 2] = ["alpha", "beta"];

/// A coordinator in the LAN's coordinator namespace with `args`, and the two host
/// daemons joined to it once it listens.
fn spread_run(lan: &Lan, tmp: &Path, name: &str, args: &[&str]) -> (Coordinator, Vec<HostDaemon>) {
    spread_run_with(lan, tmp, name, args, &[])
}

/// [`spread_run`] with `both` added to the coordinator's and the hosts' arguments.
fn spread_run_with(
    lan: &Lan,
    tmp: &Path,
    name: &str,
    args: &[&str],
    both: &[&str],
) -> (Coordinator, Vec<HostDaemon>) {
    let listen = format!("tcp/{COORDINATOR_IP}:0");
    let mut all: Vec<&str> = args.to_vec();
    all.extend(["--listen", &listen, "--hosts", "alpha,beta"]);
    all.extend_from_slice(both);
    let out = tmp.join(name);
    let c = Coordinator::start_in(&lan.coordinator_ns(), &all, &out);
    let endpoint = printed_endpoint(&out.join("stderr.txt"), Duration::from_secs(20));
    assert!(endpoint.contains(COORDINATOR_IP), "{endpoint}");
    let hosts = HOSTS
        .iter()
        .enumerate()
        .map(|(k, h)| {
            let ns = lan.host_ns(k + 1);
            HostDaemon::start_with(Some(&ns), h, &endpoint, &tmp.join("hosts"), both)
        })
        .collect();
    (c, hosts)
}

fn finish_ok(c: &mut Coordinator, hosts: &[HostDaemon], limit: Duration) -> Finished {
    let f = c.wait(limit);
    assert!(
        f.status.success(),
        "spread run failed ({}):\nstdout:\n{}\nstderr:\n{}\nhost logs:\n{}",
        f.status,
        f.stdout,
        f.stderr,
        hosts
            .iter()
            .map(|h| h.log())
            .collect::<Vec<_>>()
            .join("\n---\n")
    );
    f
}

#[test]
fn lockstep_over_two_hosts_equals_the_single_host_run() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = config("case1-state.toml");
    let cfg_s = cfg.to_string_lossy().into_owned();
    let args = ["run", &cfg_s, "--scenario", "nominal", "--quiet"];
    run_ok(&args, &tmp.path().join("local"), Duration::from_secs(120));
    let lan = Lan::create(2);
    let (mut c, hosts) = spread_run(&lan, tmp.path(), "spread", &args);
    finish_ok(&mut c, &hosts, Duration::from_secs(120));

    let one = report(&tmp.path().join("local"), "nominal");
    let two = report(&tmp.path().join("spread"), "nominal");
    assert_eq!(one.agents.len(), two.agents.len());
    for (a, b) in one.agents.iter().zip(&two.agents) {
        assert_eq!(a.events, b.events, "agent {}: events", a.id);
        assert_eq!(a.final_state, b.final_state, "agent {}: final state", a.id);
        let w = b.wire.as_ref().expect("wire figures");
        assert_eq!(w.events_counted, w.events_reported, "agent {}", a.id);
        assert_eq!(w.events_counted, b.events, "agent {}", a.id);
        // Round-robin: odd ids on alpha, even on beta.
        let want = HOSTS[(a.id - 1) % 2];
        assert_eq!(w.host.as_deref(), Some(want), "agent {}'s host", a.id);
    }
    assert_eq!(one.final_follower_error, two.final_follower_error);
    // The traces came back from the hosts: the merged trace and the figures exist.
    let dir = tmp.path().join("spread").join("nominal");
    for f in [
        "trace.csv",
        "trajectories.png",
        "trace/agent-2.csv",
        "logs/agent-3.log",
    ] {
        assert!(dir.join(f).is_file(), "{f} is missing");
    }
    // The agents ran inside the hosts' namespaces, under their daemons.
    for h in &hosts {
        assert!(
            h.log().contains("started agents"),
            "{}: {}",
            h.name,
            h.log()
        );
    }
}

#[test]
fn realtime_over_two_hosts_reports_latency_per_host_pair() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = config("case1-state.toml");
    let cfg_s = cfg.to_string_lossy().into_owned();
    let lan = Lan::create(2);
    let args = [
        "run",
        &cfg_s,
        "--scenario",
        "nominal",
        "--mode",
        "realtime",
        "--speedup",
        "4",
    ];
    let auth = tmp.path().join("swarm.auth");
    std::fs::write(&auth, "swarm:Zp3-hosts-secret\n").expect("auth file");
    let auth_s = auth.to_string_lossy().into_owned();
    let (mut c, hosts) = spread_run_with(&lan, tmp.path(), "rt", &args, &["--auth-file", &auth_s]);
    let f = finish_ok(&mut c, &hosts, Duration::from_secs(120));
    let r = report(&tmp.path().join("rt"), "nominal");
    for a in &r.agents {
        let w = a.wire.as_ref().expect("wire figures");
        assert_eq!(w.events_counted, w.events_reported, "agent {}", a.id);
    }
    assert!(r.final_follower_error < 0.05, "{}", r.final_follower_error);
    let pairs: Vec<(String, String)> = r
        .latency_by_host_pair
        .iter()
        .map(|p| (p.from_host.clone(), p.to_host.clone()))
        .collect();
    let want: Vec<(String, String)> = [
        ("alpha", "alpha"),
        ("alpha", "beta"),
        ("beta", "alpha"),
        ("beta", "beta"),
    ]
    .iter()
    .map(|(a, b)| (a.to_string(), b.to_string()))
    .collect();
    assert_eq!(pairs, want);
    for p in &r.latency_by_host_pair {
        assert!(
            p.samples > 0 && p.p50_us > 0.0 && p.p50_us <= p.p99_us,
            "{p:?}"
        );
    }
    assert!(
        f.stdout.contains("sample latency alpha → beta"),
        "{}",
        f.stdout
    );
    assert!(!f.stderr.contains("without --auth-file"), "{}", f.stderr);
}

/// A long real-time run over the two hosts, under way.
fn long_spread_run(lan: &Lan, tmp: &Path) -> (Coordinator, Vec<HostDaemon>, Vec<u32>) {
    let cfg = with_duration("case1-state.toml", 100.0, tmp);
    let cfg_s = cfg.to_string_lossy().into_owned();
    let args = [
        "run",
        &cfg_s,
        "--scenario",
        "nominal",
        "--mode",
        "realtime",
        "--speedup",
        "2",
    ];
    let (mut c, hosts) = spread_run(lan, tmp, "long", &args);
    let info = c.wait_state("running", Duration::from_secs(30));
    let pids = agent_pids(&info);
    assert_eq!(pids.len(), 10);
    assert!(pids.iter().all(|&p| p > 0 && alive(p)), "{pids:?}");
    (c, hosts, pids)
}

#[test]
fn a_killed_coordinator_leaves_no_agent_on_its_hosts() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let lan = Lan::create(2);
    let (c, hosts, pids) = long_spread_run(&lan, tmp.path());
    send_signal(c.pid(), libc::SIGKILL);
    let took = wait_gone(&pids, Duration::from_secs(5));
    assert!(took < Duration::from_secs(3), "agents lingered {took:?}");
    // The daemons outlive the run, ready for the next one.
    for h in &hosts {
        assert!(alive(h.pid()), "host {} exited:\n{}", h.name, h.log());
    }
    drop(c);
}

#[test]
fn a_killed_host_is_named_with_its_agents() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let lan = Lan::create(2);
    let (mut c, hosts, pids) = long_spread_run(&lan, tmp.path());
    send_signal(hosts[1].pid(), libc::SIGKILL);
    let f = c.wait(Duration::from_secs(15));
    assert!(!f.status.success(), "the run must fail");
    let named = f.stderr.contains("host beta was lost mid-run")
        && f.stderr.contains("agents 2, 4, 6, 8, 10");
    assert!(
        named,
        "stderr does not name beta and its agents:\n{}",
        f.stderr
    );
    wait_gone(&pids, Duration::from_secs(5));
}
