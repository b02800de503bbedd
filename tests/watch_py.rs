//! `examples/python/watch.py` against a real run (issue 19, item 3): Case 1 nominal
//! over real agent processes, in lockstep, with watch.py (the PyPI zenoh client,
//! decoding by docs/wire.md) on the router from before the first sample. Every
//! agent's non-initial samples number its `events_counted` in report.json, and every
//! instant and value equals the agent's trace (p̂ᵢ = pᵢ and ŷᵢ at the event's row,
//! a leader's vᵢ from the design), to the bit; every payload decodes in Rust to what
//! Python printed. docs/wire.md's worked example decodes to what the document says,
//! in Rust and in Python, and is a sample of this very run.
//!
//! No start-up race: the test opens the router itself (`coordinator::engine::open_router`,
//! as the coordinator does) and starts the coordinator with `--connect` only once the
//! router reports a subscriber matching the run's sample keys (the matching status
//! of a publisher declared on the router's own session): every sample the run
//! routes, the initial broadcast included, reaches watch.py.
//!
//! The interpreter: `$AFFINE_PYTHON` (`.ci/run` exports it), else the virtual
//! environment that `.ci/run` makes, created here if missing (`watch_py/python.rs`).

#[path = "watch_py/python.rs"]
mod python;
#[path = "runtime_support/mod.rs"]
mod support;
#[path = "watch_py/watcher.rs"]
mod watcher;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;
use std::time::Duration;

use design::config::{Role, Swarm};
use support::*;
use watcher::{hex, parse, Seen, Watcher};
use wire::keys::RunKeys;
use wire::{decode_sample, decode_sample_any, SampleMsg};

/// The code block after `<!-- marker -->` in docs/wire.md.
fn doc_block(marker: &str) -> String {
    let doc = read(&repo().join("docs").join("wire.md"));
    let tag = format!("<!-- {marker} -->");
    let at = doc
        .find(&tag)
        .unwrap_or_else(|| panic!("docs/wire.md has no {tag}"));
    let rest = &doc[at + tag.len()..];
    let open = rest.find("```").expect("a code block after the marker");
    let body = &rest[open..];
    let body = &body[body.find('\n').expect("a fence line") + 1..];
    body[..body.find("```").expect("a closing fence")]
        .trim()
        .to_owned()
}

/// `python watch.py --decode HEX`: (success, stdout, stderr).
fn decode_py(python: &Path, payload: &[u8]) -> (bool, String, String) {
    let hex: String = payload.iter().map(|b| format!("{b:02x}")).collect();
    let mut cmd = Command::new(python);
    cmd.arg(python::watch_py()).args(["--decode", &hex]);
    let out = python::output_within(cmd, Duration::from_secs(60), "watch.py --decode");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).trim().to_owned(),
        String::from_utf8_lossy(&out.stderr).trim().to_owned(),
    )
}

fn same(seen: &Seen, m: &SampleMsg) -> bool {
    seen.agent == m.agent as usize
        && seen.instant == m.instant
        && seen.initial == m.initial
        && seen.events == m.events
        && seen.sent_unix_ns == m.sent_unix_ns
        && seen.state == m.state
        && seen.comp == m.comp
}

/// An agent's trace, `trace/agent-<id>.csv`: (column names, rows by instant).
fn trace(dir: &Path, id: usize) -> (Vec<String>, BTreeMap<u64, Vec<String>>) {
    let path = dir.join("trace").join(format!("agent-{id}.csv"));
    let text = read(&path);
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap_or_else(|| panic!("{} is empty", path.display()))
        .split(',')
        .map(str::to_owned)
        .collect();
    let mut rows = BTreeMap::new();
    for l in lines {
        let row: Vec<String> = l.split(',').map(str::to_owned).collect();
        let k: u64 = row[0].parse().expect("k");
        // The final row (the state after the last instant) comes last; keep the
        // first row of an instant, the one of its decision.
        rows.entry(k).or_insert(row);
    }
    (header, rows)
}

fn columns(header: &[String], row: &[String], prefix: char, n: usize) -> Vec<f64> {
    (0..n)
        .map(|j| {
            let name = format!("{prefix}{j}");
            let c = header.iter().position(|h| *h == name).expect("column");
            row[c].parse().expect("a number")
        })
        .collect()
}

#[test]
fn watch_py_decodes_every_sample_of_a_case1_run_equal_to_the_report_and_trace() {
    let _serial = serial();
    let python = python::interpreter();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = config("case1-state.toml");
    let cfg_s = cfg.to_string_lossy().into_owned();
    let rt = net::runtime(1).expect("a runtime");
    let (router, endpoint) = rt
        .block_on(coordinator::engine::open_router(
            "tcp/127.0.0.1:0",
            16,
            None,
        ))
        .expect("opening a router");
    let run_id = format!("wp{}", std::process::id());
    let keys = RunKeys::new(&run_id).expect("run id");
    let mut watch = Watcher::start(&python, &endpoint, &run_id, tmp.path());
    // The router's own view: a subscriber that matches the run's sample keys.
    rt.block_on(async {
        let probe = router
            .declare_publisher(keys.sample(1))
            .await
            .expect("a probe publisher");
        let deadline = tokio::time::Instant::now() + Duration::from_secs(60);
        while !probe.matching_status().await.expect("matching").matching() {
            watch.check_running();
            assert!(
                tokio::time::Instant::now() < deadline,
                "watch.py never subscribed:\n{}",
                watch.stderr()
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        probe.undeclare().await.expect("undeclaring the probe");
    });
    let out = tmp.path().join("run");
    let args = [
        "run",
        &cfg_s,
        "--scenario",
        "nominal",
        "--mode",
        "lockstep",
        "--connect",
        &endpoint,
        "--run-id",
        &run_id,
    ];
    run_ok(&args, &out, Duration::from_secs(120));
    let report = report(&out, "nominal");
    let total: u64 = report
        .agents
        .iter()
        .map(|a| a.wire.as_ref().expect("wire figures").events_counted + 1)
        .sum();
    let lines = watch.take(total as usize, Duration::from_secs(30));
    let (status, extra) = watch.interrupt(Duration::from_secs(20));
    assert!(status.success(), "watch.py: {status}\n{}", watch.stderr());
    assert!(
        extra.is_empty(),
        "lines beyond the report's count: {extra:?}"
    );
    let summary = format!("{total} samples printed, 0 rejected");
    assert!(watch.stderr().contains(&summary), "{}", watch.stderr());

    let seen: Vec<Seen> = lines.iter().map(|l| parse(l)).collect();
    let swarm = Swarm::load(&cfg).expect("the config");
    let scenario = swarm
        .scenarios
        .iter()
        .position(|s| s.name == "nominal")
        .expect("nominal");
    let dir = out.join("nominal");
    let mut sources = BTreeSet::new();
    for r in &report.agents {
        let mine: Vec<&Seen> = seen.iter().filter(|s| s.agent == r.id).collect();
        let counted = r.wire.as_ref().expect("wire figures").events_counted;
        assert_eq!(counted, r.events, "agent {}: counted vs reported", r.id);
        assert!(mine[0].initial && mine[0].instant == 0 && mine[0].events == 0);
        let events = &mine[1..];
        assert!(events.iter().all(|s| !s.initial), "agent {}", r.id);
        assert_eq!(events.len() as u64, counted, "agent {}", r.id);
        for (i, s) in events.iter().enumerate() {
            assert_eq!(s.events, i as u64 + 1, "agent {}: events counter", r.id);
        }
        let (header, rows) = trace(&dir, r.id);
        let event_col = header.iter().position(|h| h == "event").expect("event");
        let traced: Vec<u64> = rows
            .iter()
            .filter(|(_, row)| row[event_col] == "1")
            .map(|(k, _)| *k)
            .filter(|&k| (k as usize) < report.steps)
            .collect();
        let instants: Vec<u64> = events.iter().map(|s| s.instant).collect();
        assert_eq!(instants, traced, "agent {}: event instants", r.id);
        let v: Vec<f64> = design::slices::leader_compensation(&swarm, scenario, r.id - 1)
            .expect("v")
            .iter()
            .copied()
            .collect();
        for s in &mine {
            let row = &rows[&s.instant];
            assert_eq!(s.state, columns(&header, row, 'p', 3), "agent {} p", r.id);
            let comp = match r.role {
                Role::Leader => v.clone(),
                Role::Follower => columns(&header, row, 'y', 3),
            };
            assert_eq!(s.comp, comp, "agent {} comp at {}", r.id, s.instant);
            assert_eq!(s.run.as_deref(), Some(run_id.as_str()));
            let payload = s.payload.as_ref().expect("--hex");
            let m = decode_sample(payload, 3, 3).expect("the Rust decoder");
            assert!(same(s, &m), "Python {s:?} vs Rust {m:?}");
        }
        let source: BTreeSet<_> = mine.iter().map(|s| s.source.clone()).collect();
        assert_eq!(source.len(), 1, "agent {}: one session", r.id);
        assert!(!source.contains(&None), "agent {}: no source info", r.id);
        assert!(
            sources.insert(source),
            "agent {}'s session is another's",
            r.id
        );
    }

    // The document's worked example: a sample of this run, decoded alike.
    let payload = hex(&doc_block("example: payload"));
    let m = decode_sample(&payload, 3, 3).expect("the doc's example decodes");
    let doc_line = doc_block("example: decoded");
    assert!(same(&parse(&doc_line), &m), "{doc_line} vs {m:?}");
    let (ok, py_line, err) = decode_py(&python, &payload);
    assert!(ok, "{err}");
    assert_eq!(py_line, doc_line);
    assert!(
        seen.iter().any(|s| s.agent == m.agent as usize
            && s.instant == m.instant
            && s.events == m.events
            && s.state == m.state
            && s.comp == m.comp),
        "the doc's example is no sample of Case 1 nominal in lockstep: {m:?}"
    );
    drop(router);
}

#[test]
fn watch_py_rejects_what_the_rust_decoder_rejects() {
    let python = python::interpreter();
    let good = hex(&doc_block("example: payload"));
    let m = decode_sample_any(&good).expect("the doc's example");
    // Byte 1 is the agent id (one byte: ids below 251).
    assert!(m.agent < 251);
    let f64_at = good.len() - 8;
    let mut cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty", vec![]),
        ("truncated", good[..good.len() - 1].to_vec()),
        ("trailing", [&good[..], &[0]].concat()),
        ("version 4", [&[wire::VERSION - 1], &good[1..]].concat()),
        ("agent 0", [&[wire::VERSION, 0], &good[2..]].concat()),
        (
            "varint marker 255",
            [&[wire::VERSION, 255], &good[2..]].concat(),
        ),
        (
            "agent as a u64",
            [&[wire::VERSION, 253, good[1]], &[0; 7][..], &good[2..]].concat(),
        ),
    ];
    let mut nan = good.clone();
    nan[f64_at..].copy_from_slice(&f64::NAN.to_le_bytes());
    cases.push(("NaN", nan));
    let initial_at = 2 + match good[2] {
        251 => 3,
        252 => 5,
        253 => 9,
        _ => 1,
    };
    let mut bad_bool = good.clone();
    bad_bool[initial_at] = 2;
    cases.push(("bool 2", bad_bool));
    for (what, bytes) in &cases {
        assert!(decode_sample_any(bytes).is_err(), "Rust took {what}");
        let (ok, out, err) = decode_py(&python, bytes);
        assert!(!ok && out.is_empty(), "Python took {what}: {out}");
        assert!(err.starts_with("watch.py: "), "{what}: {err}");
    }
    // A wider varint than needed is still the same message, in both.
    let wide = [&[wire::VERSION, 251, m.agent as u8, 0], &good[2..]].concat();
    assert_eq!(decode_sample_any(&wide).expect("wide agent id"), m);
    let (ok, out, err) = decode_py(&python, &wide);
    assert!(ok, "{err}");
    assert!(same(&parse(&out), &m), "{out}");
}

#[test]
fn the_docs_other_examples_are_what_the_encoder_writes() {
    use wire::{encode, Control, Status};
    // Every example starts with the wire version.
    let v = format!("{:02X}", wire::VERSION);
    // The document's text with every run of white space one space.
    let doc = read(&repo().join("docs").join("wire.md"))
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    let examples = vec![
        (
            encode(&Control::Step {
                k: 300,
                triggered: vec![5, 7],
                target_epoch: 0,
            }),
            format!("{v} 03 FB 2C 01 02 05 07 00"),
        ),
        (
            encode(&Status::StepDone {
                k: 5,
                triggered: true,
            }),
            format!("{v} 02 05 01"),
        ),
    ];
    // The varints of the encoding section, as a heartbeat's k (after `05 03`).
    for (k, varint) in [
        (250, "FA"),
        (251, "FB FB 00"),
        (1000, "FB E8 03"),
        (70000, "FC 70 11 01 00"),
    ] {
        assert!(doc.contains(&format!("{k} is `{varint}`")), "{k}");
        let bytes = encode(&Status::Heartbeat { k });
        assert_eq!(bytes, hex(&format!("{v} 03 {varint}")), "{k}");
    }
    for (bytes, text) in examples {
        assert_eq!(bytes, hex(&text), "{text}");
        assert!(
            doc.contains(&format!("`{text}`")),
            "docs/wire.md lacks `{text}`"
        );
    }
}
