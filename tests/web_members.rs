//! The live view applies the agents' Members check (issue 22, item 4): during a
//! real-time Case 1 run of two plans with `--web`, a stranger's Zenoh session first
//! puts, while plan 1 runs, traffic on plan 2's run id (samples for agent 1 far away,
//! a `Members` table of its own, plan 2's coordinator token): the page stays on plan
//! 1 until the coordinator begins plan 2. Then, in plan 2, it puts well-formed
//! samples for agent 1 with a far-away position on the run's key — from its own
//! session, with no source info, and under agent 1's own session id but stale (not
//! newer than what the view already took). The page's state (`/state.json`, read
//! over plain HTTP all along) never shows that position, every forgery is counted as
//! rejected exactly once, and the page ends on the report's counts.

mod runtime_support;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use design::config::Swarm;
use runtime_support::*;
use serde_json::Value;
use wire::keys::RunKeys;
use wire::SampleMsg;

/// Far from anything Case 1 draws.
const FAR: f64 = 1.0e6;

/// `/state.json`: the layout and the frame (HTTP/1.0, close-delimited).
fn state(addr: &str) -> Option<Value> {
    let mut s = TcpStream::connect(addr).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(5))).ok()?;
    write!(s, "GET /state.json HTTP/1.0\r\nHost: {addr}\r\n\r\n").ok()?;
    let mut text = String::new();
    s.read_to_string(&mut text).ok()?;
    let (_, body) = text.split_once("\r\n\r\n")?;
    serde_json::from_str(body).ok()
}

/// `/state.json`'s frame.
fn frame(addr: &str) -> Option<Value> {
    Some(state(addr)?["frame"].clone()).filter(|f| f.is_object())
}

/// Agent 1's position in a frame, if it has one.
fn agent_one(f: &Value) -> Option<(f64, f64)> {
    Some((f["x"][0].as_f64()?, f["y"][0].as_f64()?))
}

fn far(p: (f64, f64)) -> bool {
    p.0.abs() > FAR / 2.0 || p.1.abs() > FAR / 2.0
}

/// A stranger's traffic on `later_run`, a plan not begun yet: agent 1's samples far
/// away (with its own source info and with none), a `Members` table naming itself
/// for every agent on the plan's control key, and the plan's coordinator token, held
/// until the puts are out.
fn forge_ahead(endpoint: &str, later_run: &str, swarm: &Swarm) {
    let rt = net::runtime(1).expect("runtime");
    rt.block_on(async {
        let (d, m) = (swarm.system.dim(), swarm.system.inputs());
        let keys = RunKeys::new(later_run).expect("run id");
        let config = net::client_config(endpoint, 5000).expect("client config");
        let session = net::open(config).await.expect("opening a test session");
        let token = session
            .liveliness()
            .declare_token(keys.alive_coordinator())
            .await
            .expect("token");
        let p = net::declare_publisher(&session, keys.sample(1))
            .await
            .expect("publisher");
        let ctl = net::declare_publisher(&session, keys.control())
            .await
            .expect("publisher");
        let mine = net::source_info(&p, 1);
        let members = wire::encode(&wire::Control::Members {
            sources: vec![net::session_source(&session); swarm.n],
        });
        for k in 0..5u64 {
            let sample = wire::encode(&SampleMsg {
                agent: 1,
                instant: k,
                initial: k == 0,
                events: k,
                sent_unix_ns: net::unix_ns(),
                state: vec![FAR; d],
                comp: vec![0.0; m],
            });
            ctl.put(members.clone())
                .source_info(Some(mine.clone()))
                .await
                .expect("put");
            p.put(sample.clone())
                .source_info(Some(mine.clone()))
                .await
                .expect("put");
            p.put(sample).source_info(None).await.expect("put");
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        tokio::time::sleep(Duration::from_millis(300)).await;
        drop(token);
        let _ = session.close().await;
    })
}

/// Puts the forgeries on agent 1's key of run `run_id` at `endpoint` once agent 1's
/// initial sample is seen; returns how many it put.
fn forge(endpoint: &str, run_id: &str, swarm: &Swarm) -> u64 {
    let rt = net::runtime(1).expect("runtime");
    rt.block_on(async {
        let (d, m) = (swarm.system.dim(), swarm.system.inputs());
        let keys = RunKeys::new(run_id).expect("run id");
        let config = net::client_config(endpoint, 5000).expect("client config");
        let session = net::open(config).await.expect("opening a test session");
        // Agent 1's own source info, as a real sample of it carries it.
        let owner: Arc<Mutex<Option<zenoh::sample::SourceInfo>>> = Arc::default();
        let into = Arc::clone(&owner);
        let sub = session
            .declare_subscriber(keys.sample(1))
            .callback(move |s| {
                *into.lock().expect("owner") = s.source_info().cloned();
            })
            .await
            .expect("subscriber");
        let p = net::declare_publisher(&session, keys.sample(1))
            .await
            .expect("publisher");
        let deadline = Instant::now() + Duration::from_secs(10);
        while !p
            .matching_status()
            .await
            .map(|m| m.matching())
            .unwrap_or(false)
        {
            assert!(Instant::now() < deadline, "no subscriber matched");
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        // The owner speaks at least at each event; the initial sample came before.
        let deadline = Instant::now() + Duration::from_secs(20);
        let owner = loop {
            if let Some(o) = owner.lock().expect("owner").clone() {
                break o;
            }
            assert!(Instant::now() < deadline, "agent 1 published nothing");
            tokio::time::sleep(Duration::from_millis(5)).await;
        };
        drop(sub);
        let forged = |initial: bool, events: u64, instant: u64| {
            wire::encode(&SampleMsg {
                agent: 1,
                instant,
                initial,
                events,
                sent_unix_ns: net::unix_ns(),
                state: vec![FAR; d],
                comp: vec![0.0; m],
            })
        };
        let mine = net::source_info(&p, 1);
        let mut sent = 0;
        for round in 0..10u64 {
            // Foreign: newer than anything, from the stranger's session or none.
            let newer = forged(false, 1_000_000 + round, 1_000_000 + round);
            p.put(newer.clone())
                .source_info(Some(mine.clone()))
                .await
                .expect("put");
            p.put(newer).source_info(None).await.expect("put");
            // Stale under the owner's id: a second initial sample, and an event
            // count of 0 (a sender's counter starts at 1 after its initial sample).
            p.put(forged(true, 0, 0))
                .source_info(Some(owner.clone()))
                .await
                .expect("put");
            p.put(forged(false, 0, 50))
                .source_info(Some(owner.clone()))
                .await
                .expect("put");
            sent += 4;
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        // Let the puts leave before the session closes.
        tokio::time::sleep(Duration::from_millis(300)).await;
        let _ = session.close().await;
        sent
    })
}

/// Case 1 of 8 s with only its first two scenarios (nominal, rotation): `--scenario
/// all` runs them as two plans, with the run ids `<base>-1` and `<base>-2`.
fn two_plans(dir: &std::path::Path) -> std::path::PathBuf {
    let path = with_duration("case1-state.toml", 8.0, dir);
    let text = std::fs::read_to_string(&path).expect("the config copy");
    let (third, _) = text
        .match_indices("[[scenario]]")
        .nth(2)
        .expect("Case 1 has more than two scenarios");
    // The maneuver after them names later scenarios: it goes too.
    std::fs::write(&path, &text[..third]).expect("writing the config copy");
    path
}

#[test]
fn strangers_never_move_an_agent_on_the_page() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = two_plans(tmp.path());
    let cfg_s = cfg.to_string_lossy().into_owned();
    let swarm = Swarm::load(&cfg).expect("scenario");
    let out = tmp.path().join("run");
    let mut c = Coordinator::start(
        &[
            "run",
            &cfg_s,
            "--scenario",
            "all",
            "--mode",
            "realtime",
            "--speedup",
            "2",
            "--web",
            "--web-linger",
            "10",
        ],
        &out,
    );
    let info = c.wait_state("running", Duration::from_secs(30));
    let url = info["web"].as_str().expect("run.json's web").to_owned();
    let addr = url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .to_owned();
    let endpoint = info["endpoint"].as_str().expect("endpoint").to_owned();
    let base = info["base_run_id"].as_str().expect("base_run_id");
    let (first, second) = (format!("{base}-1"), format!("{base}-2"));
    assert_eq!(info["run_id"], first.as_str(), "{info}");

    // The page's state, read all along: agent 1 never far away, and plan 1 shown
    // until its report is written (plan 2 begins after it).
    let first_report = out.join("nominal").join("report.json");
    let done = Arc::new(AtomicBool::new(false));
    let watcher = {
        let (addr, done) = (addr.clone(), Arc::clone(&done));
        std::thread::spawn(move || {
            let mut reads = 0u64;
            while !done.load(Ordering::Relaxed) {
                let first_running = !first_report.exists();
                if let Some(v) = state(&addr) {
                    let shown = v["layout"]["scenario"].as_str().unwrap_or("").to_owned();
                    assert!(
                        !first_running || shown == "nominal",
                        "the page showed plan {shown:?} while plan 1 ran"
                    );
                    if let Some(p) = agent_one(&v["frame"]) {
                        assert!(!far(p), "the page showed a stranger's position {p:?}");
                    }
                    reads += 1;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
            reads
        })
    };
    forge_ahead(&endpoint, &second, &swarm);
    assert!(
        !out.join("nominal").join("report.json").exists(),
        "plan 1 ended before the stranger's traffic on plan 2 was out: no test"
    );
    let sent = forge(&endpoint, &second, &swarm);

    let report_path = out.join("rotation").join("report.json");
    let deadline = Instant::now() + Duration::from_secs(60);
    while !report_path.exists() {
        assert!(Instant::now() < deadline, "no report.json within 60 s");
        std::thread::sleep(Duration::from_millis(50));
    }
    let r = report(&out, "rotation");
    // The page ends on the report's counts, with every forgery rejected once.
    let deadline = Instant::now() + Duration::from_secs(15);
    let last = loop {
        let f = frame(&addr);
        if let Some(f) = &f {
            let events: Vec<u64> = r.agents.iter().map(|a| a.events).collect();
            if f["phase"] == "finished" && f["events"] == serde_json::json!(events) {
                break f.clone();
            }
        }
        assert!(
            Instant::now() < deadline,
            "the page did not end on the report's counts: {f:?}"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    done.store(true, Ordering::Relaxed);
    let reads = watcher.join().expect("the page never showed a stranger");
    assert!(reads > 10, "only {reads} reads of the page");
    let p = agent_one(&last).expect("agent 1 has a position");
    assert!(!far(p), "{p:?}");
    assert_eq!(
        last["rejected"], sent,
        "every forgery rejected, once: {last}"
    );
    for a in &r.agents {
        let w = a.wire.as_ref().expect("wire figures");
        assert_eq!(w.events_counted, w.events_reported, "agent {}", a.id);
        // The initial sample and one per event, nothing else.
        assert_eq!(
            last["samples"][a.id - 1],
            w.events_counted + 1,
            "agent {}'s samples on the page",
            a.id
        );
    }
    let f = c.wait(Duration::from_secs(60));
    assert!(f.status.success(), "{}", f.stderr);
    eprintln!(
        "{sent} forgeries on agent 1's key, all rejected by the page ({reads} reads); \
         the coordinator counted {} foreign and {} stale",
        r.agents[0].wire.as_ref().map_or(0, |w| w.foreign_on_key),
        r.agents[0].wire.as_ref().map_or(0, |w| w.stale_on_key)
    );
}
