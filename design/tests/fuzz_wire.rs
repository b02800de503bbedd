//! No panic on any input (issue 8, item 5): every `wire::decode_*` fed arbitrary bytes
//! and mutated valid messages (flipped, inserted, deleted bytes, truncations, the
//! version byte kept right so that mutations reach the body) returns `Ok` or `Err`,
//! never panics, and what it accepts is well formed. Bounded case counts: these run
//! in CI in well under a second each.

use std::sync::OnceLock;

use design::config::Swarm;
use proptest::prelude::*;
use wire::Adaptive;
use wire::{self, Control, FinalStatus, Mode, SampleMsg, Status};

fn cases(n: u32) -> ProptestConfig {
    ProptestConfig {
        cases: n,
        // Shrinking a failure is worth it; a bounded number of steps keeps it fast.
        max_shrink_iters: 200,
        ..ProptestConfig::default()
    }
}

fn swarm() -> &'static Swarm {
    static SWARM: OnceLock<Swarm> = OnceLock::new();
    SWARM.get_or_init(|| {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/case2-output.toml");
        Swarm::load(std::path::Path::new(path)).expect("case 2 loads")
    })
}

/// Valid encodings of every message kind: the seeds of the mutations.
fn valid_messages() -> &'static Vec<Vec<u8>> {
    static MSGS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    MSGS.get_or_init(|| {
        let sample = SampleMsg {
            agent: 3,
            instant: 17,
            initial: false,
            events: 4,
            sent_unix_ns: 1_700_000_000_000_000_000,
            state: vec![1.0, -2.5, 3.0],
            comp: vec![0.1, 0.2, 0.3],
        };
        let fin = FinalStatus {
            pid: 4242,
            event_steps: vec![1, 5, 9, 200],
            bytes_sent: 1234,
            dropped_samples: 1,
            foreign_samples: 2,
            stale_samples: 3,
            foreign_controls: 4,
            p_final: vec![0.5, 0.25, -1.0],
            adaptive: Adaptive {
                gamma: Some(6.5),
                varphi: None,
                phi: None,
                d: None,
            },
            steps_done: 1000,
            tick_overruns: Some(2),
            latency_p50_us: Some(300.0),
            latency_p99_us: None,
            cpu_s: 0.5,
            cpu_setup_s: 0.1,
            max_rss_kib: 9000,
            private_kib: Some(1200),
            links: vec![wire::link::LinkStats {
                from: 2,
                delivered: 10,
                dropped: 1,
                delayed: 3,
                superseded: 0,
                in_flight: 1,
            }],
            plant_extras: Vec::new(),
            latency_from: vec![wire::SenderLatency {
                from: 2,
                count: 3,
                us: vec![250, 300, 410],
            }],
        };
        vec![
            wire::encode(&sample),
            wire::encode(&Control::Target {
                epoch: 1,
                from_instant: 500,
                target: vec![1.0, 2.0, 3.0],
                v: vec![0.0, -1.0, 0.5],
            }),
            wire::encode(&Control::Start {
                mode: Mode::Realtime,
                steps: 1000,
                start_unix_ns: 5,
                period_ns: 10_000_000,
            }),
            wire::encode(&Control::Step {
                k: 9,
                triggered: vec![1, 4, 10],
                target_epoch: 0,
            }),
            wire::encode(&Control::Resume {
                mode: Mode::Lockstep,
                steps: 1000,
                start_unix_ns: 5,
                period_ns: 10_000_000,
                from_instant: 40,
                own: Some(sample.clone()),
                neighbours: vec![sample.clone()],
                events: vec![3, 17],
            }),
            wire::encode(&Control::Members {
                sources: vec![[7; 16], [200; 16]],
            }),
            wire::encode(&Status::Final(Box::new(fin))),
            wire::encode(&Status::StepDone {
                k: 3,
                triggered: true,
            }),
            wire::encode(&Status::Failed {
                message: "why".into(),
            }),
            wire::encode(&design::slice_of(swarm(), 0)),
            wire::encode(&design::slice_of(swarm(), 6)),
            wire::encode(&wire::HostRequest::Spawn(wire::SpawnOrder {
                run_id: "r1".into(),
                ids: vec![1, 2, 5],
                trace_every: 1,
                hang_timeout_ms: 1000,
                connect_timeout_ms: 5000,
                plant_timeout_ms: 10_000,
            })),
            wire::encode(&wire::HostRequest::Fetch {
                run_id: "r1".into(),
                file: "trace/agent-3.csv".into(),
            }),
            wire::encode(&wire::HostReply::Spawned { pids: vec![7, 8] }),
            wire::encode(&wire::HostEvent::Exited {
                run_id: "r1".into(),
                id: 3,
                incarnation: 1,
                wait_status: 9,
            }),
            wire::encode(&wire::HostRequest::Restart(wire::RestartOrder {
                order: wire::SpawnOrder {
                    run_id: "r1".into(),
                    ids: vec![2, 4],
                    trace_every: 10,
                    hang_timeout_ms: 3000,
                    connect_timeout_ms: 5000,
                    plant_timeout_ms: 10_000,
                },
                incarnations: vec![1, 2],
            })),
            wire::encode(&wire::HostRequest::Kill {
                run_id: "r1".into(),
                id: 4,
                incarnation: 2,
            }),
            wire::encode(&wire::HostReply::Killed { running: true }),
        ]
    })
}

/// Every decoder on `bytes`: none may panic; what they accept must be well formed.
fn decode_all(bytes: &[u8]) {
    if let Ok(s) = wire::decode_sample(bytes, 3, 3) {
        assert_eq!((s.state.len(), s.comp.len()), (3, 3));
        assert!(s.state.iter().chain(&s.comp).all(|x| x.is_finite()));
        assert!(s.agent > 0);
    }
    if let Ok(s) = wire::decode_sample_any(bytes) {
        assert!(s.state.iter().chain(&s.comp).all(|x| x.is_finite()));
    }
    match wire::decode_control(bytes) {
        Ok(Control::Start { period_ns, .. }) => assert!(period_ns > 0),
        Ok(Control::Resume {
            period_ns,
            from_instant,
            steps,
            own,
            neighbours,
            events,
            ..
        }) => {
            assert!(period_ns > 0 && from_instant <= steps);
            for s in own.iter().chain(&neighbours) {
                assert!(s.state.iter().chain(&s.comp).all(|x| x.is_finite()));
            }
            assert!(events.windows(2).all(|w| w[0] < w[1]));
        }
        _ => {}
    }
    if let Ok(Status::Final(f)) = wire::decode_status(bytes) {
        assert!(f.p_final.iter().all(|x| x.is_finite()));
    }
    if let Ok(s) = wire::decode_slice(bytes) {
        assert!(s.check().is_ok());
    }
    match wire::decode_host_request(bytes) {
        Ok(wire::HostRequest::Spawn(o)) => {
            assert!(!o.ids.is_empty() && o.ids.windows(2).all(|w| w[0] < w[1]));
        }
        Ok(wire::HostRequest::Fetch { file, .. }) => {
            assert!(!file.contains("..") && !file.starts_with('/'));
        }
        Ok(wire::HostRequest::Restart(r)) => {
            let ids = &r.order.ids;
            assert!(!ids.is_empty() && ids.windows(2).all(|w| w[0] < w[1]));
            assert_eq!(r.incarnations.len(), ids.len());
            assert!(r.incarnations.iter().all(|&n| n > 0));
        }
        Ok(wire::HostRequest::Kill { id, .. }) => assert!(id > 0),
        _ => {}
    }
    let _ = wire::decode_host_reply(bytes);
    if let Ok(wire::HostEvent::Exited { id, .. }) = wire::decode_host_event(bytes) {
        assert!(id > 0);
    }
}

/// One mutation of a byte string.
#[derive(Debug, Clone)]
enum Mutation {
    Flip { at: usize, bits: u8 },
    Set { at: usize, to: u8 },
    Insert { at: usize, byte: u8 },
    Delete { at: usize, len: usize },
    Truncate { at: usize },
    Append { bytes: Vec<u8> },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1u8..=255).prop_map(|(at, bits)| Mutation::Flip { at, bits }),
        (any::<usize>(), any::<u8>()).prop_map(|(at, to)| Mutation::Set { at, to }),
        (any::<usize>(), any::<u8>()).prop_map(|(at, byte)| Mutation::Insert { at, byte }),
        (any::<usize>(), 1usize..8).prop_map(|(at, len)| Mutation::Delete { at, len }),
        any::<usize>().prop_map(|at| Mutation::Truncate { at }),
        prop::collection::vec(any::<u8>(), 1..8).prop_map(|bytes| Mutation::Append { bytes }),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    let n = bytes.len();
    match m {
        Mutation::Flip { at, bits } if n > 0 => bytes[at % n] ^= bits,
        Mutation::Set { at, to } if n > 0 => bytes[at % n] = *to,
        Mutation::Insert { at, byte } => bytes.insert(at % (n + 1), *byte),
        Mutation::Delete { at, len } if n > 0 => {
            let start = at % n;
            bytes.drain(start..(start + len).min(n));
        }
        Mutation::Truncate { at } => bytes.truncate(at % (n + 1)),
        Mutation::Append { bytes: tail } => bytes.extend_from_slice(tail),
        _ => {}
    }
}

proptest! {
    #![proptest_config(cases(1000))]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        decode_all(&bytes);
        // The same bytes behind the right version byte reach the body decoders.
        let mut versioned = bytes;
        versioned.insert(0, wire::VERSION);
        decode_all(&versioned);
    }

    #[test]
    fn mutated_messages_never_panic(
        which in any::<prop::sample::Index>(),
        mutations in prop::collection::vec(mutation(), 1..6),
        keep_version in any::<bool>(),
    ) {
        let seeds = valid_messages();
        let mut bytes = seeds[which.index(seeds.len())].clone();
        for m in &mutations {
            apply(&mut bytes, m);
        }
        if keep_version && !bytes.is_empty() {
            bytes[0] = wire::VERSION;
        }
        decode_all(&bytes);
    }

    #[test]
    fn finite_samples_round_trip(
        agent in 1u32..,
        instant in any::<u64>(),
        events in any::<u64>(),
        initial in any::<bool>(),
        state in prop::collection::vec(-1e300f64..1e300, 3),
        comp in prop::collection::vec(-1e300f64..1e300, 3),
    ) {
        let s = SampleMsg { agent, instant, initial, events, sent_unix_ns: 0, state, comp };
        prop_assert_eq!(wire::decode_sample(&wire::encode(&s), 3, 3), Ok(s));
    }
}

#[test]
fn every_seed_is_valid() {
    for (i, bytes) in valid_messages().iter().enumerate() {
        let ok = wire::decode_sample(bytes, 3, 3).is_ok()
            || wire::decode_control(bytes).is_ok()
            || wire::decode_status(bytes).is_ok()
            || wire::decode_slice(bytes).is_ok()
            || wire::decode_host_request(bytes).is_ok()
            || wire::decode_host_reply(bytes).is_ok()
            || wire::decode_host_event(bytes).is_ok();
        assert!(ok, "seed {i} decodes as nothing");
    }
}
