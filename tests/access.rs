//! Zenoh access control on the swarm's router (`run --acl-file`, issue 10 item 5's
//! security settings): with `configs/acl-observers.json5` and an auth file whose
//! first user is `swarm`, a client logged in as `observer` sees the run's samples but
//! every sample and control message it publishes is stopped at the router — no agent
//! and not the coordinator ever counts one of them as foreign, which they would
//! without the rules (`strangers.rs` shows those counts).

mod runtime_support;

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use runtime_support::*;
use wire::keys::RunKeys;
use wire::{self, Control, SampleMsg};

/// As the observer: counts the samples it receives while it publishes forgeries on
/// every agent's sample key and the control keys for about a second. Returns
/// (samples received, forgeries sent).
fn observe_and_forge(
    endpoint: &str,
    run_id: &str,
    n: usize,
    creds: &net::Credentials,
) -> (u64, u64) {
    let rt = net::runtime(1).expect("runtime");
    rt.block_on(async {
        let keys = RunKeys::new(run_id).expect("run id");
        let config = net::client_config_with(endpoint, 5000, Some(creds)).expect("config");
        let session = net::open(config).await.expect("the observer may join");
        let seen = Arc::new(AtomicU64::new(0));
        let s = Arc::clone(&seen);
        let _sub = session
            .declare_subscriber(keys.all_samples())
            .callback(move |_| {
                s.fetch_add(1, Ordering::Relaxed);
            })
            .await
            .expect("the observer may subscribe");
        let mut publishers = Vec::new();
        for id in 1..=n {
            publishers.push(
                net::declare_publisher(&session, keys.sample(id))
                    .await
                    .expect("pub"),
            );
        }
        let control = net::declare_publisher(&session, keys.control())
            .await
            .expect("pub");
        // The observer learns of the subscribers (so its puts do leave its session):
        // the router, not the client, must stop them.
        let deadline = Instant::now() + Duration::from_secs(5);
        while !publishers[0]
            .matching_status()
            .await
            .map(|m| m.matching())
            .unwrap_or(false)
        {
            assert!(
                Instant::now() < deadline,
                "the observer's publisher never matched"
            );
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        let mut sent = 0;
        for round in 0..100u64 {
            for (i, p) in publishers.iter().enumerate() {
                let forged = SampleMsg {
                    agent: (i + 1) as u32,
                    instant: round,
                    initial: false,
                    events: 1_000_000 + round,
                    sent_unix_ns: net::unix_ns(),
                    state: vec![9.0; 3],
                    comp: vec![9.0; 3],
                };
                p.put(wire::encode(&forged)).await.expect("put");
                sent += 1;
            }
            control
                .put(wire::encode(&Control::Stop))
                .await
                .expect("put");
            sent += 1;
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        let _ = session.close().await;
        (seen.load(Ordering::Relaxed), sent)
    })
}

#[test]
fn observers_watch_but_cannot_speak() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let auth = tmp.path().join("swarm.auth");
    std::fs::write(&auth, "swarm:Sw4rm-pass\nobserver:0bserver-pass\n").expect("auth file");
    let observer = net::Credentials {
        user: "observer".into(),
        password: "0bserver-pass".into(),
    };
    let cfg = with_duration("case1-state.toml", 30.0, tmp.path());
    let (cfg_s, auth_s) = (
        cfg.to_string_lossy().into_owned(),
        auth.to_string_lossy().into_owned(),
    );
    let acl = repo().join("configs").join("acl-observers.json5");
    let acl_s = acl.to_string_lossy().into_owned();
    let out = tmp.path().join("run");
    let args = [
        "run",
        &cfg_s,
        "--scenario",
        "nominal",
        "--mode",
        "realtime",
        "--speedup",
        "4",
        "--auth-file",
        &auth_s,
        "--acl-file",
        &acl_s,
    ];
    let mut c = Coordinator::start(&args, &out);
    let info = c.wait_state("running", Duration::from_secs(30));
    let endpoint = info["endpoint"].as_str().expect("endpoint").to_owned();
    let run_id = info["run_id"].as_str().expect("run id").to_owned();
    let (seen, sent) = observe_and_forge(&endpoint, &run_id, 10, &observer);
    assert!(
        read(&out.join("run.json")).contains("\"running\""),
        "the run ended too soon"
    );
    let f = c.wait(Duration::from_secs(90));
    assert!(f.status.success(), "the run failed:\n{}", f.stderr);
    assert!(seen > 0, "the observer saw no sample");
    assert_eq!(sent, 1100);
    let r = report(&out, "nominal");
    for a in &r.agents {
        let w = a.wire.as_ref().expect("wire figures");
        assert_eq!(w.events_counted, w.events_reported, "agent {}", a.id);
        let rejected = (
            w.foreign_samples,
            w.stale_samples,
            w.dropped_samples,
            w.foreign_controls,
        );
        assert_eq!(rejected, (0, 0, 0, 0), "agent {} heard the observer", a.id);
        assert_eq!((w.foreign_on_key, w.stale_on_key), (0, 0), "agent {}", a.id);
    }
    let ctl = r.control.as_ref().expect("control totals");
    assert_eq!(
        (
            ctl.foreign_samples,
            ctl.stale_samples,
            ctl.malformed_samples
        ),
        (0, 0, 0)
    );
}

#[test]
fn a_bad_acl_file_fails_before_any_process() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let auth = tmp.path().join("a.auth");
    std::fs::write(&auth, "swarm:x\n").expect("auth");
    let acl = tmp.path().join("bad.json5");
    std::fs::write(&acl, "{ enabled: true, rules: 7 }").expect("acl");
    let out = std::process::Command::new(bin())
        .arg("run")
        .arg(config("case1-state.toml"))
        .arg("--auth-file")
        .arg(&auth)
        .arg("--acl-file")
        .arg(&acl)
        .arg("--out")
        .arg(tmp.path().join("o"))
        .output()
        .expect("coordinator");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("access-control file") && stderr.contains("bad.json5"),
        "{stderr}"
    );
}
