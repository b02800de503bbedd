//! Strangers on the router (issue 8, items 4 and 5): a separate zenoh client attached
//! to a running swarm's router floods every kind of key — the members' sample keys,
//! a non-member's, the control keys, the status keys — with random payloads,
//! well-formed forgeries from its own session, and replays of real samples it
//! captured (with and without their original source info).
//!
//! The run must complete, every agent's `events_counted` must equal its
//! `events_reported`, and every rejection must be counted exactly where it belongs:
//! foreign (not the owner's session), stale (a replay), malformed (garbage under the
//! owner's name), at every listening agent and at the coordinator. In lockstep the run
//! is still the reference, bit for bit. (`failures.rs` and `runtime.rs` hold the other
//! swarm tests.) Ports are chosen at run time, multicast is off, every wait has a
//! deadline, swarms run one at a time.

mod runtime_support;

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use design::config::Swarm;
use runtime_support::*;
use wire::keys::{parse_agent_key, RunKeys};
use wire::{self, Control, SampleMsg, Status};
use zenoh::pubsub::Publisher;
use zenoh::sample::Sample;

/// What the stranger published, by where it must be counted.
#[derive(Debug, Default)]
struct Sent {
    /// Per agent index: messages on its sample key not from its session.
    foreign_on_key: Vec<u64>,
    /// Per agent index: replays of its samples under its own source info.
    stale_on_key: Vec<u64>,
    /// Per agent index: garbage under its own source info.
    malformed_on_key: Vec<u64>,
    /// Messages on the sample key of an id outside the swarm.
    elsewhere: u64,
    /// Messages on the broadcast control key.
    control: u64,
    /// Per agent index: messages on its own control key.
    control_direct: Vec<u64>,
    /// Messages on the status keys.
    status: u64,
}

/// A small deterministic generator of random payloads.
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// 0–120 random bytes, half of them behind the right version byte.
    fn payload(&mut self) -> Vec<u8> {
        let len = (self.next() % 121) as usize;
        let mut v: Vec<u8> = (0..len).map(|_| self.next() as u8).collect();
        if self.next() & 1 == 0 {
            v.insert(0, wire::VERSION);
        }
        v
    }
}

async fn publisher(session: &zenoh::Session, key: String) -> Publisher<'static> {
    let p = net::declare_publisher(session, key.clone())
        .await
        .expect("publisher");
    // A put made before the subscribers are known here may be lost.
    let deadline = Instant::now() + Duration::from_secs(5);
    while !p
        .matching_status()
        .await
        .map(|m| m.matching())
        .unwrap_or(false)
    {
        assert!(Instant::now() < deadline, "no subscriber matched {key}");
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    p
}

async fn put(p: &Publisher<'_>, bytes: Vec<u8>, source: Option<zenoh::sample::SourceInfo>) {
    p.put(bytes).source_info(source).await.expect("put");
}

/// Captures real samples for a while, then floods every key of run `run_id` at
/// `endpoint`. Returns what it sent.
fn flood(endpoint: &str, run_id: &str, swarm: &Swarm) -> Sent {
    let rt = net::runtime(1).expect("runtime");
    rt.block_on(async {
        let n = swarm.n;
        let (d, m) = (swarm.system.dim(), swarm.system.inputs());
        let keys = RunKeys::new(run_id).expect("run id");
        let config = net::client_config(endpoint, 5000).expect("client config");
        let session = net::open(config).await.expect("opening a test session");

        // Capture real samples (with their source info) until a few of every agent's
        // are in, or for at most 3 s.
        let captured: Arc<Mutex<Vec<Sample>>> = Arc::default();
        let into = Arc::clone(&captured);
        let sub = session
            .declare_subscriber(keys.all_samples())
            .callback(move |s| into.lock().expect("capture").push(s))
            .await
            .expect("capture subscriber");
        let deadline = Instant::now() + Duration::from_secs(3);
        while Instant::now() < deadline && captured.lock().expect("capture").len() < 4 * n {
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        drop(sub);
        let captured: Vec<Sample> = captured.lock().expect("capture").clone();
        assert!(!captured.is_empty(), "captured no sample");
        // The owner's source info of each agent, as a real sample carried it.
        let mut owner: Vec<Option<zenoh::sample::SourceInfo>> = vec![None; n];
        for s in &captured {
            if let Some((_, id, _)) = parse_agent_key(s.key_expr().as_str()) {
                owner[id - 1] = s.source_info().cloned();
            }
        }

        let mut sent = Sent {
            foreign_on_key: vec![0; n],
            stale_on_key: vec![0; n],
            malformed_on_key: vec![0; n],
            control_direct: vec![0; n],
            ..Sent::default()
        };
        let mut noise = Noise(0x9e37_79b9_7f4a_7c15);
        let mut samples = Vec::new();
        for id in 1..=n {
            samples.push(publisher(&session, keys.sample(id)).await);
        }
        for (i, p) in samples.iter().enumerate() {
            let own = Some(net::source_info(p, 1));
            for _ in 0..3 {
                put(p, noise.payload(), None).await;
                put(p, noise.payload(), own.clone()).await;
            }
            // A sample from the future under our own name: were it taken, the
            // owner's real samples would look stale from then on.
            let forged = SampleMsg {
                agent: (i + 1) as u32,
                instant: 1 << 40,
                initial: false,
                events: 1 << 40,
                sent_unix_ns: 0,
                state: vec![0.0; d],
                comp: vec![0.0; m],
            };
            put(p, wire::encode(&forged), own.clone()).await;
            put(p, wire::encode(&forged), None).await;
            sent.foreign_on_key[i] += 8;
            // Garbage under the owner's name gets past the session check and is
            // dropped as malformed.
            if let Some(o) = &owner[i] {
                put(p, noise.payload(), Some(o.clone())).await;
                sent.malformed_on_key[i] += 1;
            }
        }
        // Replays of real samples: under their own source info they are stale, under
        // none foreign.
        for s in captured.iter().take(60) {
            let Some((_, id, _)) = parse_agent_key(s.key_expr().as_str()) else {
                continue;
            };
            let p = &samples[id - 1];
            let bytes = s.payload().to_bytes().into_owned();
            put(p, bytes.clone(), s.source_info().cloned()).await;
            put(p, bytes, None).await;
            sent.stale_on_key[id - 1] += 1;
            sent.foreign_on_key[id - 1] += 1;
        }
        // A key of no member.
        let stray = publisher(&session, keys.sample(n + 5)).await;
        for _ in 0..4 {
            put(&stray, noise.payload(), None).await;
        }
        sent.elsewhere += 4;
        // Control: garbage and well-formed orders that would end or derail the run.
        let ctl = publisher(&session, keys.control()).await;
        let orders = [
            wire::encode(&Control::Stop),
            wire::encode(&Control::Step {
                k: 0,
                triggered: vec![1],
                target_epoch: 0,
            }),
            wire::encode(&Control::Members {
                sources: vec![[0; 16]; n],
            }),
        ];
        for o in &orders {
            put(&ctl, o.clone(), Some(net::source_info(&ctl, 1))).await;
            put(&ctl, noise.payload(), None).await;
        }
        sent.control += 2 * orders.len() as u64;
        for id in 1..=n {
            let p = publisher(&session, keys.control_for(id)).await;
            put(
                &p,
                wire::encode(&Control::Stop),
                Some(net::source_info(&p, 1)),
            )
            .await;
            put(&p, noise.payload(), None).await;
            sent.control_direct[id - 1] += 2;
        }
        // Status: a forged failure would end the run, a forged final would fake it.
        for id in 1..=n {
            let p = publisher(&session, keys.status(id)).await;
            let failed = Status::Failed {
                message: "forged".into(),
            };
            put(&p, wire::encode(&failed), Some(net::source_info(&p, 1))).await;
            put(&p, noise.payload(), None).await;
            sent.status += 2;
        }
        let _ = session.close().await;
        sent
    })
}

/// Every rejection counted where it belongs, every event counted once.
fn assert_counted(r: &report::Report, swarm: &Swarm, sent: &Sent) {
    let c = r.control.as_ref().expect("control totals");
    let sum = |v: &[u64]| v.iter().sum::<u64>();
    assert_eq!(
        c.foreign_samples,
        sum(&sent.foreign_on_key) + sent.elsewhere,
        "{c:?}"
    );
    assert_eq!(c.stale_samples, sum(&sent.stale_on_key), "{c:?}");
    assert_eq!(c.malformed_samples, sum(&sent.malformed_on_key), "{c:?}");
    assert_eq!(c.foreign_status, sent.status, "{c:?}");
    for a in &r.agents {
        let i = a.id - 1;
        let w = a.wire.as_ref().expect("wire figures");
        assert_eq!(w.events_counted, w.events_reported, "agent {}", a.id);
        assert_eq!(w.events_reported, a.events, "agent {}", a.id);
        assert_eq!(w.foreign_on_key, sent.foreign_on_key[i], "agent {}", a.id);
        assert_eq!(w.stale_on_key, sent.stale_on_key[i], "agent {}", a.id);
        let over = |v: &[u64]| -> u64 { swarm.neighbours[i].iter().map(|nb| v[nb.index]).sum() };
        assert_eq!(
            (w.foreign_samples, w.stale_samples, w.dropped_samples),
            (
                over(&sent.foreign_on_key),
                over(&sent.stale_on_key),
                over(&sent.malformed_on_key)
            ),
            "agent {}: foreign, stale, malformed samples",
            a.id
        );
        assert_eq!(
            w.foreign_controls,
            sent.control + sent.control_direct[i],
            "agent {}",
            a.id
        );
    }
}

/// Starts `args`, floods the run once it is running, and waits for its end.
fn flooded_run(args: &[&str], cfg: &std::path::Path, run: &std::path::Path) -> Sent {
    let mut c = Coordinator::start(args, run);
    let info = c.wait_state("running", Duration::from_secs(30));
    let endpoint = info["endpoint"].as_str().expect("endpoint").to_owned();
    let run_id = info["run_id"].as_str().expect("run_id").to_owned();
    let swarm = Swarm::load(cfg).expect("config");
    let started = Instant::now();
    let sent = flood(&endpoint, &run_id, &swarm);
    let state = read(&run.join("run.json"));
    assert!(
        state.contains("\"running\""),
        "the run ended before the flood did: the counts would race"
    );
    eprintln!("flood: {:?}, {sent:?}", started.elapsed());
    let f = c.wait(Duration::from_secs(90));
    assert!(
        f.status.success(),
        "the run must survive strangers:\n{}",
        f.stderr
    );
    sent
}

#[test]
fn strangers_change_nothing_in_lockstep() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = with_duration("case2-output.toml", 60.0, tmp.path());
    let (sim, run) = (tmp.path().join("sim"), tmp.path().join("run"));
    simulate(&cfg, "nominal", &sim);
    let cfg_s = cfg.to_string_lossy().into_owned();
    let sent = flooded_run(&["run", &cfg_s, "--scenario", "nominal"], &cfg, &run);
    let swarm = Swarm::load(&cfg).expect("config");
    let r = report(&run, "nominal");
    assert_counted(&r, &swarm, &sent);
    // Rejected, never acted on: the run is still the reference, bit for bit.
    let reference = report(&sim, "nominal");
    for (x, y) in reference.agents.iter().zip(&r.agents) {
        assert_eq!(x.events, y.events, "agent {}", x.id);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&x.final_state), bits(&y.final_state), "agent {}", x.id);
    }
    for file in ["events.csv", "trace.csv"] {
        assert_eq!(
            read(&sim.join("nominal").join(file)),
            read(&run.join("nominal").join(file)),
            "{file}"
        );
    }
}

#[test]
fn strangers_change_nothing_in_real_time() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = with_duration("case1-state.toml", 10.0, tmp.path());
    let run = tmp.path().join("run");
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
    let sent = flooded_run(&args, &cfg, &run);
    let swarm = Swarm::load(&cfg).expect("config");
    let r = report(&run, "nominal");
    assert_counted(&r, &swarm, &sent);
    assert!(
        r.final_leader_error < 1e-2 && r.final_follower_error < 1e-2,
        "real-time errors {} / {}",
        r.final_leader_error,
        r.final_follower_error
    );
}

/// Whether a client with `credentials` can open a session on the router at
/// `endpoint` within a second.
fn can_join(endpoint: &str, credentials: Option<&net::Credentials>) -> bool {
    let rt = net::runtime(1).expect("runtime");
    rt.block_on(async {
        let config = net::client_config_with(endpoint, 2000, credentials).expect("client config");
        match tokio::time::timeout(Duration::from_secs(5), net::open(config)).await {
            Ok(Ok(session)) => {
                let _ = session.close().await;
                true
            }
            Ok(Err(e)) => {
                eprintln!("refused: {e}");
                false
            }
            Err(_) => false,
        }
    })
}

#[test]
fn with_an_auth_file_strangers_cannot_join() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = with_duration("case1-state.toml", 20.0, tmp.path());
    let auth = tmp.path().join("swarm.auth");
    std::fs::write(&auth, "agent:correct-horse\nspare:battery-staple\n").expect("auth file");
    let run = tmp.path().join("run");
    let (cfg_s, auth_s) = (
        cfg.to_string_lossy().into_owned(),
        auth.to_string_lossy().into_owned(),
    );
    let mut c = Coordinator::start(
        &[
            "run",
            &cfg_s,
            "--scenario",
            "nominal",
            "--auth-file",
            &auth_s,
        ],
        &run,
    );
    let info = c.wait_state("running", Duration::from_secs(30));
    let endpoint = info["endpoint"].as_str().expect("endpoint").to_owned();
    let wrong = net::Credentials {
        user: "agent".into(),
        password: "guess".into(),
    };
    let spare = net::Credentials {
        user: "spare".into(),
        password: "battery-staple".into(),
    };
    assert!(
        can_join(&endpoint, Some(&spare)),
        "a listed user could not join"
    );
    assert!(!can_join(&endpoint, None), "joined without credentials");
    assert!(
        !can_join(&endpoint, Some(&wrong)),
        "joined with a wrong password"
    );
    let f = c.wait(Duration::from_secs(90));
    assert!(
        f.status.success(),
        "the authenticated run failed:\n{}",
        f.stderr
    );
    let r = report(&run, "nominal");
    for a in &r.agents {
        let w = a.wire.as_ref().expect("wire figures");
        assert_eq!(w.events_counted, w.events_reported, "agent {}", a.id);
    }
}
