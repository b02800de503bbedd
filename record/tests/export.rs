//! The export of a finished run: the reference runs Case 1 (state-based) and Case 2
//! (output-based) writing the agents' trace CSVs as a run does, and the recording
//! made from them holds every sample the reference broadcast, re-encoded
//! bit-for-bit but for the send time, with the scene, events and states; a
//! decimated trace gives no sample channels.

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

use control::trace::AgentCsv;
use design::Swarm;
use record::export::{export_run, ExportOptions};
use record::read::McapFile;
use record::{meta, RecordMeta};

/// Every agent's broadcasts: (instant, state, comp), the initial one first.
type Sent = Vec<Vec<(u64, Vec<f64>, Vec<f64>)>>;

fn config(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(name)
}

/// Runs the reference of the swarm's first plan for `steps` instants, writing
/// `dir/trace/agent-<id>.csv` every `every`-th instant; returns every agent's
/// broadcasts (instant, state, comp), the initial one first.
fn run(swarm: &Swarm, steps: usize, every: u64, dir: &Path) -> Sent {
    let mut plan = swarm.plans("all").unwrap().remove(0);
    plan.steps = steps;
    let mut sim = design::reference(swarm, &plan).unwrap();
    std::fs::create_dir_all(dir.join("trace")).unwrap();
    let mut csvs: Vec<_> = (0..swarm.n)
        .map(|i| {
            let f = File::create(dir.join("trace").join(format!("agent-{}.csv", i + 1))).unwrap();
            AgentCsv::new(design::trace_meta(swarm, i), every, f).unwrap()
        })
        .collect();
    let broadcast = |sim: &control::reference::Reference, i: usize, k: u64| {
        let s = sim.nodes[i].agent().sample();
        (
            k,
            s.state.iter().copied().collect(),
            s.comp.iter().copied().collect(),
        )
    };
    let mut sent: Vec<Vec<_>> = (0..swarm.n).map(|i| vec![broadcast(&sim, i, 0)]).collect();
    while !sim.done() {
        let k = sim.k as u64;
        let triggered = sim.decide().to_vec();
        for i in 0..swarm.n {
            if triggered[i] {
                sent[i].push(broadcast(&sim, i, k));
            }
            csvs[i]
                .record(k, sim.nodes[i].agent(), triggered[i], false)
                .unwrap();
        }
        sim.advance().unwrap();
    }
    for (i, csv) in csvs.iter_mut().enumerate() {
        csv.record(steps as u64, sim.nodes[i].agent(), false, true)
            .unwrap();
    }
    csvs.into_iter().for_each(|c| c.finish().unwrap());
    sent
}

fn export(name: &str, every: u64) -> (Swarm, Sent, McapFile, bool) {
    let swarm = Swarm::load(&config(name)).unwrap();
    let dir = std::env::temp_dir().join(format!(
        "record-export-{}-{name}-{every}",
        std::process::id()
    ));
    let sent = run(&swarm, 400, every, &dir);
    let mut plan = swarm.plans("all").unwrap().remove(0);
    plan.steps = 400;
    let out = dir.join("run.mcap");
    let opts = ExportOptions {
        start_ns: 5_000_000_000,
        run_id: "exp1".to_owned(),
        frame_every: 10,
    };
    let mut m = RecordMeta::new(BTreeMap::from([("scenario".to_owned(), plan.name.clone())]));
    m.leaders = swarm.leaders().map(|i| i as u32 + 1).collect();
    let exported = export_run(&dir, &swarm, &plan, &out, m, &opts).unwrap();
    let f = McapFile::open(&out).unwrap();
    assert_eq!(f.counts().unwrap(), exported.stats.messages);
    std::fs::remove_dir_all(&dir).ok();
    (swarm, sent, f, exported.samples)
}

fn check_samples(name: &str) {
    let (swarm, sent, f, samples) = export(name, 1);
    assert!(samples, "every instant traced: samples re-encoded");
    let (d, m) = (swarm.system.dim(), swarm.system.inputs());
    let counts = f.counts().unwrap();
    let mut events = 0;
    for (i, sent) in sent.iter().enumerate() {
        let id = i as u32 + 1;
        let msgs = f.messages(&meta::sample_topic(id)).unwrap();
        assert_eq!(msgs.len(), sent.len(), "{name}: agent {id}'s samples");
        events += sent.len() as u64 - 1;
        for (j, (msg, (k, state, comp))) in msgs.iter().zip(sent).enumerate() {
            let s = wire::decode_sample(&msg.data, d, m).unwrap();
            assert_eq!(s.agent, id);
            assert_eq!(s.instant, *k);
            assert_eq!(s.initial, j == 0);
            assert_eq!(s.events, j as u64);
            assert_eq!(&s.state, state, "{name}: agent {id} at {k}");
            assert_eq!(&s.comp, comp, "{name}: agent {id} at {k}");
            assert_eq!(
                msg.log_time,
                5_000_000_000 + k * (swarm.dt * 1e9).round() as u64
            );
        }
        let ch = &f.channels_of(&meta::sample_topic(id))[0];
        assert_eq!(ch.metadata["key"], format!("affine/exp1/agent/{id}/sample"));
        assert_eq!(counts[&meta::state_topic(id)], 401);
    }
    assert!(events > 0);
    assert_eq!(counts[meta::EVENTS], events);
    assert_eq!(counts[meta::POSITIONS], 41);
    assert_eq!(counts[meta::EDGES], 41);
    assert!(counts[meta::TARGETS] >= 1);
    // The last state row is the final state, named as in the trace.
    let (_, last) = f.first_last(&meta::state_topic(1)).unwrap().unwrap();
    let v = last.json().unwrap();
    assert_eq!(v["k"], 400);
    assert!(v["gamma"].is_number(), "{v}");
    let (_, last) = f
        .first_last(&meta::state_topic(swarm.n as u32))
        .unwrap()
        .unwrap();
    let v = last.json().unwrap();
    for name in ["varphi", "phi", "d"] {
        assert!(v[name].is_number(), "{v}");
    }
}

#[test]
fn a_state_based_run_exports_its_samples_bit_for_bit() {
    check_samples("case1-state.toml");
}

#[test]
fn an_output_based_run_exports_its_samples_bit_for_bit() {
    check_samples("case2-output.toml");
}

#[test]
fn a_decimated_trace_exports_no_samples() {
    let (swarm, _, f, samples) = export("case1-state.toml", 10);
    assert!(!samples);
    let counts = f.counts().unwrap();
    assert!(!counts.contains_key(&meta::sample_topic(1)));
    assert_eq!(counts[&meta::state_topic(1)], 41);
    assert!(counts[meta::EVENTS] > 0);
    assert_eq!(
        f.metadata().unwrap()[0].1["scenario"],
        swarm.plans("all").unwrap()[0].name
    );
}
