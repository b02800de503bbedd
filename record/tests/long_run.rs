//! A long run (10⁶ instants, 3 agents, agent i broadcasting every (i + 1)-th instant)
//! through the threaded writer: the process's resident memory stays within a bound
//! while it is written, no sample is lost, and the file reads back.
//!
//! Alone in its own test binary, so that no other test's memory is counted. Meant
//! for `cargo test --release -p record` (a few seconds); in a debug build it runs
//! 10⁵ instants.

use std::collections::BTreeMap;

use record::read::McapFile;
use record::{meta, RecordMeta, Recording, StateRow};
use wire::SampleMsg;

const AGENTS: u32 = 3;
const DT_NS: u64 = 1_000_000;

fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    pages * 4096
}

#[test]
fn a_long_run_stays_bounded_in_memory() {
    let steps: u64 = if cfg!(debug_assertions) {
        100_000
    } else {
        1_000_000
    };
    let dir = std::env::temp_dir().join(format!("record-long-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("long.mcap");
    let keys: Vec<String> = (1..=AGENTS)
        .map(|i| format!("affine/long/agent/{i}/sample"))
        .collect();

    let before = resident_bytes();
    let started = std::time::Instant::now();
    let rec = Recording::create(&path, RecordMeta::new(BTreeMap::new())).unwrap();
    let mut peak = 0u64;
    let mut peak_pending = 0usize;
    let mut msg = SampleMsg {
        agent: 0,
        instant: 0,
        initial: false,
        events: 0,
        sent_unix_ns: 0,
        state: vec![0.0; 4],
        comp: vec![0.0; 2],
    };
    for k in 0..=steps {
        let log = k * DT_NS;
        let t = k as f64 * 1e-3;
        for i in (1..=AGENTS).filter(|&i| k.is_multiple_of(u64::from(i) + 1)) {
            msg.agent = i;
            msg.instant = k;
            msg.initial = k == 0;
            msg.events = k;
            msg.sent_unix_ns = log;
            for (j, x) in msg.state.iter_mut().enumerate() {
                *x = (t + j as f64 + f64::from(i)).sin();
            }
            msg.comp[0] = t.cos();
            let bytes = wire::encode(&msg);
            rec.sample(i, &keys[i as usize - 1], &bytes, log, log + 17);
            if k > 0 {
                rec.event(i, k, t, log);
            }
        }
        if k.is_multiple_of(100) {
            let points: Vec<(u32, [f64; 3])> = (1..=AGENTS)
                .map(|i| (i, [t.sin() * f64::from(i), t.cos(), 0.0]))
                .collect();
            rec.positions(log, &points);
            for i in 1..=AGENTS {
                let row = StateRow {
                    k,
                    t,
                    p: msg.state.clone(),
                    z: Vec::new(),
                    y: vec![0.0; 2],
                    named: vec![("varphi", t), ("phi", 1.0), ("d", 2.0)],
                    events: 1,
                };
                rec.state(i, log, &row);
            }
        }
        if k.is_multiple_of(10_000) {
            peak = peak.max(resident_bytes().saturating_sub(before));
            peak_pending = peak_pending.max(rec.pending_bytes());
        }
    }
    let stats = rec.finish().unwrap();
    peak = peak.max(resident_bytes().saturating_sub(before));
    let elapsed = started.elapsed();
    eprintln!(
        "{steps} instants: {} messages, {} bytes on disk, {} chunks, peak RSS growth {} KiB, \
         peak queue {} KiB, dropped {}, blocked {}, {elapsed:?}",
        stats.total(),
        stats.bytes,
        stats.chunks,
        peak / 1024,
        peak_pending / 1024,
        stats.dropped,
        stats.blocked
    );
    assert!(
        peak < 64 << 20,
        "resident memory grew by {} MiB",
        peak >> 20
    );
    let mut events = 0;
    for i in 1..=AGENTS {
        let samples = steps / (u64::from(i) + 1) + 1;
        assert_eq!(stats.count(&meta::sample_topic(i)), samples, "agent {i}");
        events += samples - 1;
    }
    assert_eq!(stats.count(meta::EVENTS), events);

    // The summary is there and agrees, without reading the messages.
    let f = McapFile::open(&path).unwrap();
    let s = f.statistics().unwrap();
    assert_eq!(s.message_count, stats.total());
    assert_eq!(s.chunk_count, stats.chunks);
    assert_eq!(f.counts_from_statistics(), stats.messages);
    assert_eq!(s.message_end_time, steps * DT_NS);
    drop(f);
    std::fs::remove_dir_all(&dir).ok();
}
