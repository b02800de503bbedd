//! TLS on the swarm's links (issue 22, part 3): `--tls-ca`, `--tls-cert`, `--tls-key`
//! on `run`, `host`, `agent` and `monitor`, with certificates made at run time
//! (`runtime_support::certs`, rcgen).
//!
//! - Case 1 in lockstep over TLS (the router on tls/127.0.0.1:<run-time port>, every
//!   agent a TLS client presenting its certificate) equals `simulate` to the bit.
//! - A real-time run over TLS with `--auth-file` and `--acl-file`: a member's client
//!   joins; a client whose certificate another CA signed, one with no certificate,
//!   one speaking plain TCP to the TLS port and one with the right certificate but no
//!   password cannot open a session; a `monitor` over TLS (as an ACL observer) sees
//!   every agent's events; every count exact.
//! - Host daemons in network namespaces join the coordinator's router over TLS (with
//!   authentication on every router, access control on the coordinator's), and the
//!   spread lockstep run equals `simulate`. Needs root, as `hosts.rs`.
//!
//! Bad files and flags that do not fit are in `tls_errors.rs`.
//!
//! Ports are chosen at run time, multicast is off, every wait has a deadline, swarms
//! run one at a time (`serial`).

mod runtime_support;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use runtime_support::certs;
use runtime_support::hosts::{printed_endpoint, HostDaemon, Lan, COORDINATOR_IP};
use runtime_support::*;

fn bits(xs: &[f64]) -> Vec<u64> {
    xs.iter().map(|x| x.to_bits()).collect()
}

/// The lockstep run in `run` equals the reference in `sim` (events, final states,
/// adaptive parameters, events.csv, trace.csv), and its counts on the wire are exact.
fn assert_same_as_simulate(sim: &Path, run: &Path, scenario: &str) {
    let (a, b) = (report(sim, scenario), report(run, scenario));
    assert_eq!(b.mode, "lockstep");
    assert_eq!(a.agents.len(), b.agents.len());
    for (x, y) in a.agents.iter().zip(&b.agents) {
        assert_eq!(x.events, y.events, "agent {} events", x.id);
        assert_eq!(bits(&x.final_state), bits(&y.final_state), "agent {}", x.id);
        let (p, q) = (&x.adaptive, &y.adaptive);
        for (u, v) in [
            (p.gamma, q.gamma),
            (p.varphi, q.varphi),
            (p.phi, q.phi),
            (p.d, q.d),
        ] {
            assert_eq!(u.map(f64::to_bits), v.map(f64::to_bits), "agent {}", x.id);
        }
        let w = y.wire.as_ref().expect("wire figures");
        assert_eq!(w.events_counted, w.events_reported, "agent {}", x.id);
        assert_eq!(w.events_counted, y.events, "agent {}", x.id);
    }
    for file in ["events.csv", "trace.csv"] {
        let (p, q) = (sim.join(scenario).join(file), run.join(scenario).join(file));
        assert!(
            read(&p) == read(&q) && !read(&p).is_empty(),
            "{file} differs between {} and {}",
            p.display(),
            q.display()
        );
    }
}

#[test]
fn lockstep_over_tls_equals_simulate() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let pki = certs::make(&tmp.path().join("certs"), &["127.0.0.1", "localhost"]);
    let cfg = config("case1-state.toml");
    let cfg_s = cfg.to_string_lossy().into_owned();
    let (sim, run) = (tmp.path().join("sim"), tmp.path().join("run"));
    simulate(&cfg, "nominal", &sim);
    let mut args = vec!["run", &cfg_s, "--scenario", "nominal"];
    let flags = pki.flags();
    args.extend(flags.iter().map(String::as_str));
    let f = run_ok(&args, &run, Duration::from_secs(120));
    assert!(
        f.stderr.contains("listening on tls/127.0.0.1:"),
        "{}",
        f.stderr
    );
    let info: serde_json::Value =
        serde_json::from_str(&read(&run.join("run.json"))).expect("run.json");
    assert!(
        info["endpoint"]
            .as_str()
            .is_some_and(|e| e.starts_with("tls/")),
        "{info}"
    );
    assert_same_as_simulate(&sim, &run, "nominal");
}

/// Whether a client session opens on the router at `endpoint`: Ok, or why not. The
/// client gives up after 1.5 s of retries; the whole attempt has a 10 s deadline.
fn join(
    endpoint: &str,
    credentials: Option<&net::Credentials>,
    tls: Option<&net::Tls>,
) -> Result<(), String> {
    let rt = net::runtime(1).expect("runtime");
    rt.block_on(async {
        let config = net::client_config_tls(endpoint, 1500, credentials, tls)
            .map_err(|e| format!("config: {e}"))?;
        match tokio::time::timeout(Duration::from_secs(10), net::open(config)).await {
            Ok(Ok(session)) => {
                let _ = session.close().await;
                Ok(())
            }
            Ok(Err(e)) => Err(e.to_string()),
            Err(_) => Err("no answer within 10 s".into()),
        }
    })
}

fn tls(ca: Option<&Path>, cert: Option<&Path>, key: Option<&Path>) -> net::Tls {
    net::Tls::read(ca, cert, key)
        .expect("the test's files are good")
        .expect("some files")
}

/// Waits for `child` to exit (killing it after `limit`); returns its stdout.
fn wait_output(mut child: std::process::Child, limit: Duration, what: &str) -> String {
    let deadline = Instant::now() + limit;
    while child.try_wait().expect("polling").is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("{what} did not exit within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().expect("output");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{what} failed: {stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

#[test]
fn strangers_cannot_open_a_session_on_a_tls_router() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let pki = certs::make(&tmp.path().join("certs"), &["127.0.0.1", "localhost"]);
    let cfg = with_duration("case1-state.toml", 30.0, tmp.path());
    let auth = tmp.path().join("swarm.auth");
    std::fs::write(&auth, "swarm:Tls-swarm-pw\nobserver:Tls-observer-pw\n").expect("auth");
    let observer = tmp.path().join("observer.auth");
    std::fs::write(&observer, "observer:Tls-observer-pw\n").expect("auth");
    let acl = config("acl-observers.json5");
    let (cfg_s, auth_s, acl_s) = (
        cfg.to_string_lossy().into_owned(),
        auth.to_string_lossy().into_owned(),
        acl.to_string_lossy().into_owned(),
    );
    let flags = pki.flags();
    let mut args = vec![
        "run",
        &cfg_s,
        "--scenario",
        "nominal",
        "--mode",
        "realtime",
        "--speedup",
        "2",
        "--auth-file",
        &auth_s,
        "--acl-file",
        &acl_s,
    ];
    args.extend(flags.iter().map(String::as_str));
    let out = tmp.path().join("run");
    let mut c = Coordinator::start(&args, &out);
    c.wait_state("spawned", Duration::from_secs(30));
    // A monitor over TLS, logged in as an observer (the ACL lets it only watch).
    let monitor = Command::new(bin())
        .args(["monitor", "--json", "--interval-ms", "100", "--out"])
        .arg(&out)
        .arg("--auth-file")
        .arg(&observer)
        .args(&flags)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting the monitor");
    let info = c.wait_state("running", Duration::from_secs(30));
    let endpoint = info["endpoint"].as_str().expect("endpoint").to_owned();
    assert!(endpoint.starts_with("tls/127.0.0.1:"), "{endpoint}");
    let plain = endpoint.replacen("tls/", "tcp/", 1);

    let member = net::Credentials {
        user: "swarm".into(),
        password: "Tls-swarm-pw".into(),
    };
    let ours = tls(Some(&pki.ca), Some(&pki.cert), Some(&pki.key));
    let strangers = tls(
        Some(&pki.ca),
        Some(&pki.stranger_cert),
        Some(&pki.stranger_key),
    );
    let no_cert = tls(Some(&pki.ca), None, None);
    join(&endpoint, Some(&member), Some(&ours)).expect("a member could not join");
    for (what, ep, creds, files) in [
        (
            "a certificate of another CA",
            &endpoint,
            Some(&member),
            Some(&strangers),
        ),
        ("no certificate", &endpoint, Some(&member), Some(&no_cert)),
        ("plain TCP to the TLS port", &plain, Some(&member), None),
        (
            "the certificate but no password",
            &endpoint,
            None,
            Some(&ours),
        ),
    ] {
        match join(ep, creds, files) {
            Ok(()) => panic!("a client with {what} opened a session"),
            Err(e) => eprintln!("refused, {what}: {e}"),
        }
    }
    // The router was there all along: a member still joins.
    join(&endpoint, Some(&member), Some(&ours)).expect("a member could not join after");

    let f = c.wait(Duration::from_secs(90));
    assert!(f.status.success(), "the TLS run failed:\n{}", f.stderr);
    let r = report(&out, "nominal");
    assert!(r.final_follower_error < 0.05, "{}", r.final_follower_error);
    let stdout = wait_output(monitor, Duration::from_secs(15), "the monitor");
    let line = stdout
        .lines()
        .last()
        .expect("the monitor's final JSON line");
    let seen: serde_json::Value = serde_json::from_str(line).expect("final JSON");
    let agents = seen["agents"].as_array().expect("agents");
    assert_eq!(agents.len(), r.agents.len(), "{line}");
    for (m, a) in agents.iter().zip(&r.agents) {
        let w = a.wire.as_ref().expect("wire figures");
        assert_eq!(w.events_counted, w.events_reported, "agent {}", a.id);
        assert_eq!(
            m["events"].as_u64(),
            Some(w.events_counted),
            "agent {}",
            a.id
        );
    }
}

#[test]
fn host_daemons_join_over_tls() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let pki = certs::make(
        &tmp.path().join("certs"),
        &["127.0.0.1", "localhost", COORDINATOR_IP],
    );
    let cfg = config("case1-state.toml");
    let cfg_s = cfg.to_string_lossy().into_owned();
    let sim = tmp.path().join("sim");
    simulate(&cfg, "nominal", &sim);
    let auth = tmp.path().join("swarm.auth");
    std::fs::write(&auth, "swarm:Tls-hosts-pw\n").expect("auth file");
    // Authentication and TLS on every router; access control on the coordinator's
    // only: a host's router reaches the coordinator's by connecting to it, so the
    // coordinator's router never logs in to the host's and that link would match no
    // user subject of an ACL there (the default deny cuts the host off).
    let mut on_hosts: Vec<String> = vec!["--auth-file".into(), auth.to_string_lossy().into_owned()];
    on_hosts.extend(pki.flags());
    let acl = config("acl-observers.json5").to_string_lossy().into_owned();
    let mut on_coordinator = on_hosts.clone();
    on_coordinator.extend(["--acl-file".to_owned(), acl]);
    let (on_hosts, on_coordinator) = (strs(&on_hosts), strs(&on_coordinator));
    let listen = format!("tls/{COORDINATOR_IP}:0");
    let mut args = vec![
        "run",
        &cfg_s,
        "--scenario",
        "nominal",
        "--quiet",
        "--listen",
        &listen,
        "--hosts",
        "alpha,beta",
    ];
    args.extend_from_slice(&on_coordinator);

    let lan = Lan::create(2);
    let run = tmp.path().join("spread");
    let mut c = Coordinator::start_in(&lan.coordinator_ns(), &args, &run);
    let endpoint = printed_endpoint(&run.join("stderr.txt"), Duration::from_secs(20));
    assert!(
        endpoint.starts_with(&format!("tls/{COORDINATOR_IP}:")),
        "{endpoint}"
    );
    let hosts: Vec<HostDaemon> = ["alpha", "beta"]
        .iter()
        .enumerate()
        .map(|(k, h)| {
            let ns = lan.host_ns(k + 1);
            HostDaemon::start_with(
                Some(&ns),
                h,
                &endpoint,
                &tmp.path().join("hosts"),
                &on_hosts,
            )
        })
        .collect();
    let f = c.wait(Duration::from_secs(120));
    let logs = || {
        hosts
            .iter()
            .map(|h| h.log())
            .collect::<Vec<_>>()
            .join("\n---\n")
    };
    assert!(
        f.status.success(),
        "the spread TLS run failed:\n{}\nhost logs:\n{}",
        f.stderr,
        logs()
    );
    assert_same_as_simulate(&sim, &run, "nominal");
    let r = report(&run, "nominal");
    for a in &r.agents {
        let want = ["alpha", "beta"][(a.id - 1) % 2];
        let host = a.wire.as_ref().and_then(|w| w.host.as_deref());
        assert_eq!(host, Some(want), "agent {}'s host", a.id);
    }
    for h in &hosts {
        let log = h.log();
        assert!(
            log.contains("router on tls/127.0.0.1:"),
            "{}: {log}",
            h.name
        );
        assert!(log.contains("started agents"), "{}: {log}", h.name);
    }
}
