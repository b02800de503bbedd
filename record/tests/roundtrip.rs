//! A synthetic recording (5 agents, 1000 instants) written through the threaded
//! writer and read back with the mcap crate's reader: channels, schemas, encodings,
//! counts per agent, first and last messages, metadata, summary; and an unwritable
//! path refused with its name.

use std::collections::BTreeMap;

use record::read::McapFile;
use record::{meta, RecordError, RecordMeta, Recording, StateRow};
use wire::SampleMsg;

const N: u32 = 5;
const STEPS: u64 = 1000;
const DT_NS: u64 = 10_000_000;
const START_NS: u64 = 1_700_000_000_000_000_000;

fn position(i: u32, k: u64) -> [f64; 3] {
    let t = k as f64 * 0.01;
    [f64::from(i) + t.cos(), f64::from(i) * 0.5 + t.sin(), 0.0]
}

fn meta() -> RecordMeta {
    let mut m = RecordMeta::new(BTreeMap::from([
        ("scenario".to_owned(), "nominal".to_owned()),
        ("mode".to_owned(), "lockstep".to_owned()),
        ("rule".to_owned(), "adaptive".to_owned()),
        ("run_id".to_owned(), "test42".to_owned()),
    ]));
    m.leaders = vec![1, 2, 3];
    m
}

fn key(i: u32) -> String {
    wire::keys::RunKeys::new("test42")
        .unwrap()
        .sample(i as usize)
}

/// Agent i broadcasts at instant 0 (its initial sample) and every (i + 1)-th instant.
fn fires(i: u32, k: u64) -> bool {
    k == 0 || k.is_multiple_of(u64::from(i) + 1)
}

fn payload(i: u32, k: u64, events: u64) -> Vec<u8> {
    let p = position(i, k);
    wire::encode(&SampleMsg {
        agent: i,
        instant: k,
        initial: k == 0,
        events,
        sent_unix_ns: START_NS + k * DT_NS + 1234,
        state: vec![p[0], p[1]],
        comp: vec![0.5 * p[0]],
    })
}

fn write(path: &std::path::Path) -> record::RecordStats {
    let rec = Recording::create(path, meta()).unwrap();
    let producer = rec.recorder();
    let worker = std::thread::spawn(move || {
        let mut events = vec![0u64; N as usize + 1];
        for k in 0..=STEPS {
            let log = START_NS + k * DT_NS;
            let points: Vec<(u32, [f64; 3])> = (1..=N).map(|i| (i, position(i, k))).collect();
            if k == 0 {
                let targets: Vec<_> = (1..=N).map(|i| (i, [f64::from(i), 0.0, 0.0])).collect();
                producer.targets(log, &targets);
                producer.edges(log, &[(1, 2), (2, 3), (3, 4), (4, 5), (5, 1)], &targets);
            }
            producer.positions(log, &points);
            for i in 1..=N {
                if fires(i, k) {
                    if k > 0 {
                        events[i as usize] += 1;
                        producer.event(i, k, k as f64 * 0.01, log);
                    }
                    let bytes = payload(i, k, events[i as usize]);
                    producer.sample(i, &key(i), &bytes, log, log + 1234);
                }
                let p = position(i, k);
                let row = StateRow {
                    k,
                    t: k as f64 * 0.01,
                    p: vec![p[0], p[1]],
                    z: Vec::new(),
                    y: if i > 3 { vec![0.1] } else { Vec::new() },
                    named: if i > 3 {
                        vec![("varphi", 1.0), ("phi", 2.0), ("d", f64::NAN)]
                    } else {
                        vec![("gamma", k as f64)]
                    },
                    events: u64::from(fires(i, k) && k > 0),
                };
                producer.state(i, log, &row);
            }
        }
    });
    worker.join().unwrap();
    rec.finish().unwrap()
}

fn samples_of(i: u32) -> u64 {
    (0..=STEPS).filter(|&k| fires(i, k)).count() as u64
}

#[test]
fn a_synthetic_run_reads_back_with_the_mcap_reader() {
    let dir = std::env::temp_dir().join(format!("record-roundtrip-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.mcap");
    let stats = write(&path);
    assert_eq!(stats.dropped, 0, "nothing dropped on a short run");
    assert!(stats.chunks >= 1);

    let f = McapFile::open(&path).unwrap();
    // Channels, schemas and encodings.
    for i in 1..=N {
        let ch = f.channels_of(&meta::sample_topic(i));
        assert_eq!(ch.len(), 1, "one sample channel for agent {i}");
        let ch = &ch[0];
        assert_eq!(ch.message_encoding, "bincode");
        let (name, _) = ch.schema.clone().unwrap();
        assert_eq!(name, format!("affine.SampleMsg.v{}", wire::VERSION));
        assert_eq!(ch.metadata.get("key"), Some(&key(i)));
        assert!(String::from_utf8_lossy(&ch.schema_data).contains("docs/wire.md"));
        let st = &f.channels_of(&meta::state_topic(i))[0];
        assert_eq!(st.message_encoding, "json");
        assert_eq!(
            st.schema,
            Some(("affine.AgentState".to_owned(), "jsonschema".to_owned()))
        );
    }
    for topic in [meta::POSITIONS, meta::TARGETS, meta::EDGES] {
        let ch = &f.channels_of(topic)[0];
        assert_eq!(
            ch.schema,
            Some(("foxglove.SceneUpdate".to_owned(), "jsonschema".to_owned()))
        );
        let schema: serde_json::Value = serde_json::from_slice(&ch.schema_data).unwrap();
        assert_eq!(schema["title"], "foxglove.SceneUpdate");
    }
    assert_eq!(
        f.channels_of(meta::EVENTS)[0].schema.as_ref().unwrap().0,
        "affine.Event"
    );

    // Counts per topic: by reading every message, and from the summary's statistics.
    let counts = f.counts().unwrap();
    assert_eq!(counts, f.counts_from_statistics());
    assert_eq!(counts, stats.messages);
    for i in 1..=N {
        assert_eq!(counts[&meta::sample_topic(i)], samples_of(i), "agent {i}");
        assert_eq!(counts[&meta::state_topic(i)], STEPS + 1);
    }
    let events: u64 = (1..=N).map(|i| samples_of(i) - 1).sum();
    assert_eq!(counts[meta::EVENTS], events);
    assert_eq!(counts[meta::POSITIONS], STEPS + 1);
    assert_eq!(counts[meta::TARGETS], 1);
    assert_eq!(counts[meta::EDGES], 1);
    let s = f.statistics().unwrap();
    assert_eq!(s.message_count, stats.total());
    assert_eq!(s.message_start_time, START_NS);
    assert_eq!(s.message_end_time, START_NS + STEPS * DT_NS);
    assert!(
        !f.summary().chunk_indexes.is_empty(),
        "a chunk index to seek by"
    );

    // Samples are the very bytes written, and decode with wire's decoder.
    let samples = f.messages(&meta::sample_topic(3)).unwrap();
    assert_eq!(samples[0].data, payload(3, 0, 0));
    assert_eq!(samples[1].data, payload(3, 4, 1));
    assert_eq!(samples[1].log_time, START_NS + 4 * DT_NS);
    assert_eq!(samples[1].publish_time, START_NS + 4 * DT_NS + 1234);
    let last = wire::decode_sample(&samples.last().unwrap().data, 2, 1).unwrap();
    assert_eq!(last.instant, 1000);
    assert_eq!(last.events, samples_of(3) - 1);

    // First and last positions equal what was written.
    let (first, last) = f.first_last(meta::POSITIONS).unwrap().unwrap();
    assert_eq!(first.log_time, START_NS);
    assert_eq!(last.log_time, START_NS + STEPS * DT_NS);
    for (m, k) in [(&first, 0), (&last, STEPS)] {
        let v = m.json().unwrap();
        let entities = v["entities"].as_array().unwrap();
        assert_eq!(entities.len(), N as usize);
        for (e, i) in entities.iter().zip(1..=N) {
            assert_eq!(e["id"], format!("agent-{i}"));
            let pos = &e["spheres"][0]["pose"]["position"];
            let p = position(i, k);
            assert_eq!(pos["x"].as_f64().unwrap(), p[0]);
            assert_eq!(pos["y"].as_f64().unwrap(), p[1]);
            assert_eq!(pos["z"].as_f64().unwrap(), 0.0);
        }
        assert_eq!(v["deletions"], serde_json::json!([]));
    }
    let edges = f
        .first_last(meta::EDGES)
        .unwrap()
        .unwrap()
        .0
        .json()
        .unwrap();
    let line = &edges["entities"][0]["lines"][0];
    assert_eq!(line["type"], 2);
    assert_eq!(line["points"].as_array().unwrap().len(), 10);

    // States: the trace's names, NaN as null.
    let (_, st) = f.first_last(&meta::state_topic(5)).unwrap().unwrap();
    let v = st.json().unwrap();
    assert_eq!(v["k"], STEPS);
    assert_eq!(v["varphi"], 1.0);
    assert!(v["d"].is_null());
    assert_eq!(v["y"], serde_json::json!([0.1]));

    // Metadata.
    let md = f.metadata().unwrap();
    assert_eq!(md.len(), 1);
    assert_eq!(md[0].0, "affine-swarm");
    assert_eq!(md[0].1["scenario"], "nominal");
    assert_eq!(md[0].1["mode"], "lockstep");
    assert_eq!(md[0].1["rule"], "adaptive");
    assert_eq!(md[0].1["run_id"], "test42");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_unwritable_path_is_refused_with_its_name() {
    let path = std::env::temp_dir()
        .join(format!("record-no-such-dir-{}", std::process::id()))
        .join("run.mcap");
    let err = Recording::create(&path, meta()).err().unwrap();
    assert!(matches!(err, RecordError::Io { .. }), "{err:?}");
    let text = err.to_string();
    assert!(text.contains(&path.display().to_string()), "{text}");
}

#[test]
fn a_full_queue_drops_plot_messages_and_never_samples() {
    let dir = std::env::temp_dir().join(format!("record-full-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("full.mcap");
    let options = record::RecordOptions {
        queue: 8,
        plot_bytes: 1024,
    };
    let rec = Recording::with_options(&path, meta(), options).unwrap();
    let producers: Vec<_> = (1..=2u32)
        .map(|i| {
            let p = rec.recorder();
            std::thread::spawn(move || {
                let points: Vec<(u32, [f64; 3])> = (1..=10).map(|j| (j, [1.0; 3])).collect();
                for k in 0..5_000u64 {
                    p.sample(i, &key(i), &payload(i, k, k), k, k);
                    p.positions(k, &points);
                }
            })
        })
        .collect();
    producers.into_iter().for_each(|p| p.join().unwrap());
    let stats = rec.finish().unwrap();
    assert_eq!(stats.count(&meta::sample_topic(1)), 5_000);
    assert_eq!(stats.count(&meta::sample_topic(2)), 5_000);
    assert!(stats.dropped > 0, "{stats:?}");
    assert_eq!(stats.count(meta::POSITIONS) + stats.dropped, 10_000);
    let f = McapFile::open(&path).unwrap();
    assert_eq!(f.counts().unwrap(), stats.messages);
    std::fs::remove_dir_all(&dir).ok();
}
