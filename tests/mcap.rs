//! MCAP recordings (issue 19): `run --record`, `simulate --record` and `coordinator
//! export`, read back with the mcap crate's reader (`record::read`).
//!
//! - a lockstep Case 1 nominal run: one sample channel per agent (schema
//!   `affine.SampleMsg.v<wire::VERSION>`, bincode), as many messages as report.json's
//!   `events_counted` plus the initial broadcast, each decoding to the sample the
//!   reference broadcast (the same as `simulate --record`'s); the events, targets,
//!   edges, positions and state rows; first and last positions equal the trace's;
//!   the metadata (scenario, mode, rule, run id);
//! - `export` of that run's directory: the same channels and counts, the same samples
//!   (send times aside);
//! - a real-time run: the same counts, log times on the wall clock;
//! - `simulate --scenario all --record`: one file per plan, counts per report;
//! - an unwritable path: a clear error naming it, and no agent process spawned.
//!
//! Swarms run one at a time (`serial`); every wait has a deadline; ports are chosen
//! at run time.

mod runtime_support;

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

use design::config::Swarm;
use record::read::McapFile;
use report::Report;
use runtime_support::*;

const SCHEMA: &str = "affine.SampleMsg.v";

fn open(path: &Path) -> McapFile {
    McapFile::open(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()))
}

fn metadata(file: &McapFile) -> BTreeMap<String, String> {
    let records = file.metadata().expect("metadata");
    records
        .into_iter()
        .find(|(name, _)| name == record::meta::METADATA_NAME)
        .map(|(_, m)| m)
        .expect("an affine-swarm metadata record")
}

/// Agent `id`'s position in a `/swarm/positions` message.
fn position_of(msg: &record::read::OwnedMessage, id: usize) -> [f64; 3] {
    let v = msg.json().expect("positions are JSON");
    let name = format!("agent-{id}");
    let e = v["entities"]
        .as_array()
        .expect("entities")
        .iter()
        .find(|e| e["id"] == name.as_str())
        .unwrap_or_else(|| panic!("no entity {name}"));
    let p = &e["spheres"][0]["pose"]["position"];
    [
        p["x"].as_f64().unwrap(),
        p["y"].as_f64().unwrap(),
        p["z"].as_f64().unwrap(),
    ]
}

fn close(a: [f64; 3], b: [f64; 3]) -> bool {
    a.iter()
        .zip(&b)
        .all(|(x, y)| (x - y).abs() <= 1e-12 * x.abs().max(1.0))
}

/// The first and last row's position of every agent, from `trace.csv` (merged).
fn trace_ends(swarm: &Swarm, dir: &Path) -> Vec<([f64; 3], [f64; 3])> {
    let text = read(&dir.join("trace.csv"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .filter(|l| !l.is_empty())
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let (first, last) = (&rows[0], rows.last().unwrap());
    (1..=swarm.n)
        .map(|id| {
            let at = |row: &Vec<f64>| {
                let state: Vec<f64> = (0..swarm.system.dim())
                    .map(|j| {
                        let c = header
                            .iter()
                            .position(|h| *h == format!("a{id}.p{j}"))
                            .expect("a p column");
                        row[c]
                    })
                    .collect();
                record::export::position(swarm, &state)
            };
            (at(first), at(last))
        })
        .collect()
}

/// What every recording of a plan must hold, against its report and trace;
/// `initial`: whether each sample channel starts with the initial broadcast.
/// Returns the decoded samples per agent.
fn check_recording(
    file: &McapFile,
    swarm: &Swarm,
    report: &Report,
    dir: &Path,
    mode: &str,
) -> Vec<Vec<wire::SampleMsg>> {
    let counts = file.counts().expect("counting");
    assert_eq!(
        counts,
        file.counts_from_statistics(),
        "statistics vs messages"
    );
    let meta = metadata(file);
    assert_eq!(meta["scenario"], report.scenario);
    assert_eq!(meta["mode"], mode);
    assert_eq!(meta["rule"], report.rule);
    assert!(!meta["run_id"].is_empty());
    let (d, m) = (swarm.system.dim(), swarm.system.inputs());
    let dt_ns = swarm.dt * 1e9;
    let mut all = Vec::new();
    for a in &report.agents {
        let topic = record::meta::sample_topic(a.id as u32);
        let channels = file.channels_of(&topic);
        assert_eq!(channels.len(), 1, "{topic}: one channel");
        let (schema, _) = channels[0].schema.clone().expect("a schema");
        assert_eq!(schema, format!("{SCHEMA}{}", wire::VERSION));
        assert_eq!(channels[0].message_encoding, "bincode");
        let events = match &a.wire {
            Some(w) => {
                assert_eq!(w.events_counted, a.events);
                w.events_counted
            }
            None => a.events,
        };
        assert_eq!(
            counts.get(&topic).copied(),
            Some(events + 1),
            "{topic}: events_counted + the initial broadcast"
        );
        let msgs = file.messages(&topic).expect("messages");
        let decoded: Vec<wire::SampleMsg> = msgs
            .iter()
            .map(|msg| wire::decode_sample(&msg.data, d, m).expect("a wire sample"))
            .collect();
        assert!(decoded[0].initial && decoded[0].instant == 0);
        assert!(decoded[1..].iter().all(|s| !s.initial));
        assert_eq!(decoded.last().unwrap().events, events);
        for (msg, s) in msgs.iter().zip(&decoded) {
            assert_eq!(msg.publish_time, s.sent_unix_ns, "publish time: when sent");
            if mode == "realtime" {
                // The wall clock when the coordinator received it.
                assert!(msg.log_time >= s.sent_unix_ns.saturating_sub(1_000_000_000));
            } else {
                assert_eq!(msg.log_time, (s.instant as f64 * dt_ns).round() as u64);
            }
        }
        let state = record::meta::state_topic(a.id as u32);
        assert_eq!(
            counts.get(&state).copied(),
            Some(report.steps as u64 + 1),
            "{state}: every trace row"
        );
        all.push(decoded);
    }
    let total: u64 = report.agents.iter().map(|a| a.events).sum();
    assert_eq!(counts.get(record::meta::EVENTS).copied(), Some(total));
    for topic in [record::meta::TARGETS, record::meta::EDGES] {
        assert!(counts.get(topic).copied().unwrap_or(0) >= 1, "{topic}");
    }
    let (first, last) = file
        .first_last(record::meta::POSITIONS)
        .expect("reading positions")
        .expect("positions");
    if mode != "realtime" {
        assert_eq!(first.log_time, 0);
    }
    for (i, (p0, p1)) in trace_ends(swarm, dir).into_iter().enumerate() {
        assert!(
            close(position_of(&first, i + 1), p0),
            "agent {}: first",
            i + 1
        );
        assert!(
            close(position_of(&last, i + 1), p1),
            "agent {}: last",
            i + 1
        );
    }
    all
}

/// Samples equal but for their send time.
fn same_samples(a: &[Vec<wire::SampleMsg>], b: &[Vec<wire::SampleMsg>], what: &str) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.len(), y.len(), "{what}: samples of agent {}", x[0].agent);
        for (s, t) in x.iter().zip(y) {
            let mut t = t.clone();
            t.sent_unix_ns = s.sent_unix_ns;
            assert_eq!(s, &t, "{what}");
        }
    }
}

#[test]
fn lockstep_simulate_and_export_recordings_agree() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = config("case1-state.toml");
    let cfg_s = cfg.to_string_lossy().into_owned();
    let swarm = Swarm::load(&cfg).expect("Case 1");
    let (run, sim) = (tmp.path().join("run"), tmp.path().join("sim"));
    let (run_rec, sim_rec, exp_rec) = (
        tmp.path().join("run.mcap"),
        tmp.path().join("sim.mcap"),
        tmp.path().join("export.mcap"),
    );
    let run_rec_s = run_rec.to_string_lossy().into_owned();
    run_ok(
        &[
            "run",
            &cfg_s,
            "--scenario",
            "nominal",
            "--quiet",
            "--record",
            &run_rec_s,
        ],
        &run,
        Duration::from_secs(90),
    );
    let r = report(&run, "nominal");
    let live = check_recording(
        &open(&run_rec),
        &swarm,
        &r,
        &run.join("nominal"),
        "lockstep",
    );
    let sim_rec_s = sim_rec.to_string_lossy().into_owned();
    simulate_with(&cfg, "nominal", &sim, &["--record", sim_rec_s.as_str()]);
    let rs = report(&sim, "nominal");
    let simulated = check_recording(
        &open(&sim_rec),
        &swarm,
        &rs,
        &sim.join("nominal"),
        "in-process",
    );
    same_samples(&live, &simulated, "run vs simulate");
    let dir = run.join("nominal");
    let dir_s = dir.to_string_lossy().into_owned();
    let exp_s = exp_rec.to_string_lossy().into_owned();
    let output = std::process::Command::new(bin())
        .args(["export", &dir_s, "--mcap", &exp_s])
        .output()
        .expect("running export");
    assert!(
        output.status.success(),
        "export failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let exported = check_recording(&open(&exp_rec), &swarm, &r, &dir, "lockstep");
    same_samples(&live, &exported, "run vs export");
}

#[test]
fn realtime_recording_is_on_the_wall_clock() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = config("case1-state.toml");
    let cfg_s = cfg.to_string_lossy().into_owned();
    let swarm = Swarm::load(&cfg).expect("Case 1");
    let run = tmp.path().join("run");
    let rec = tmp.path().join("rt.mcap");
    let rec_s = rec.to_string_lossy().into_owned();
    let before = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    run_ok(
        &[
            "run",
            &cfg_s,
            "--scenario",
            "nominal",
            "--mode",
            "realtime",
            "--speedup",
            "4",
            "--quiet",
            "--record",
            &rec_s,
        ],
        &run,
        Duration::from_secs(90),
    );
    let r = report(&run, "nominal");
    let file = open(&rec);
    check_recording(&file, &swarm, &r, &run.join("nominal"), "realtime");
    let (first, last) = file
        .first_last(record::meta::POSITIONS)
        .unwrap()
        .expect("positions");
    assert!(first.log_time >= before, "wall clock, not k·dt");
    // 10 s of run time at 4×: about 2.5 s between the first and the last row.
    let span = (last.log_time - first.log_time) as f64 / 1e9;
    assert!((span - 2.5).abs() < 1e-6, "{span} s");
}

#[test]
fn simulate_all_writes_one_file_per_plan() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = config("case1-state.toml");
    let swarm = Swarm::load(&cfg).expect("Case 1");
    let sim = tmp.path().join("sim");
    let base = tmp.path().join("rec.mcap");
    let base_s = base.to_string_lossy().into_owned();
    simulate_with(&cfg, "all", &sim, &["--record", base_s.as_str()]);
    assert!(
        !base.exists(),
        "several plans: no file without a plan's name"
    );
    for row in CASE1 {
        let path = tmp.path().join(format!("rec.{row}.mcap"));
        let r = report(&sim, row);
        check_recording(&open(&path), &swarm, &r, &sim.join(row), "in-process");
    }
}

#[test]
fn an_unwritable_path_fails_before_any_agent() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg_s = config("case1-state.toml").to_string_lossy().into_owned();
    let bad = "/nonexistent/dir/x.mcap";
    let out = tmp.path().join("run");
    let started = Instant::now();
    let mut c = Coordinator::start(
        &["run", &cfg_s, "--scenario", "nominal", "--record", bad],
        &out,
    );
    let f = c.wait(Duration::from_secs(30));
    assert!(!f.status.success());
    assert!(
        f.stderr.contains(bad),
        "the error names the path: {}",
        f.stderr
    );
    assert!(
        !f.stderr.contains("listening on"),
        "no router was opened: {}",
        f.stderr
    );
    assert!(!out.join("run.json").exists(), "no plan started");
    assert!(!out.join("nominal").exists(), "no agent wrote anything");
    assert!(started.elapsed() < Duration::from_secs(30));

    let sim = tmp.path().join("sim");
    let output = std::process::Command::new(bin())
        .args(["simulate", &cfg_s, "--scenario", "nominal", "--out"])
        .arg(&sim)
        .args(["--record", bad])
        .output()
        .expect("running simulate");
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains(bad), "{stderr}");
    assert!(!sim.join("nominal").join("report.json").exists());
}
