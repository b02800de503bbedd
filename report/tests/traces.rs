//! Traces written by the control core's hand-rolled CSV writer read back by
//! `report::read_csv`: decimated as asked, events carried, the plant's own columns
//! (a unicycle's heading and speed) in place.

use std::path::Path;

use control::trace::AgentCsv;
use control::Node;
use design::config::Swarm;
use report::read_csv;

fn load(name: &str) -> Swarm {
    let path = format!("{}/../configs/{name}", env!("CARGO_MANIFEST_DIR"));
    Swarm::load(Path::new(&path)).unwrap()
}

#[test]
fn a_streamed_trace_reads_back_decimated() {
    let swarm = load("case1-state.toml");
    let node = Node::new(&design::slice_of(&swarm, 6)).unwrap();
    let meta = design::trace_meta(&swarm, 6);
    let mut bytes = Vec::new();
    let mut csv = AgentCsv::new(meta, 2, &mut bytes).unwrap();
    for k in 0..7 {
        csv.record(k, node.agent(), k == 3, false).unwrap();
    }
    csv.record(7, node.agent(), false, true).unwrap();
    csv.finish().unwrap();
    // Written every 2nd instant and the final one: k = 0, 2, 4, 6, 7.
    let all = read_csv(&meta, 1, bytes.as_slice()).unwrap();
    assert_eq!(all.ks, vec![0, 2, 4, 6, 7]);
    assert_eq!(all.event, vec![false, false, true, false, false]);
    assert_eq!(all.p_at(0), node.agent().p().as_slice());
    // Keeping every 3rd row (and the last): rows 0 and 3 (k = 0, 6), then k = 7;
    // the event of k = 3 is carried to the next kept row.
    let kept = read_csv(&meta, 3, bytes.as_slice()).unwrap();
    assert_eq!(kept.ks, vec![0, 6, 7]);
    assert_eq!(kept.event, vec![false, true, false]);
    // The writer's bytes are what a CSV library writes for plain fields.
    let text = String::from_utf8(bytes).unwrap();
    assert!(text.starts_with("k,t,p0,p1,p2,z0") || text.starts_with("k,t,p0,p1,p2,y0"));
    assert!(text.ends_with('\n') && !text.contains('"') && !text.contains('\r'));
}

#[test]
fn a_unicycle_trace_carries_heading_and_speed() {
    let swarm = load("case2-unicycle.toml");
    let mut node = Node::new(&design::slice_of(&swarm, 0)).unwrap();
    let meta = design::trace_meta(&swarm, 0);
    assert!(meta
        .columns("")
        .ends_with(&["theta".into(), "speed".into(), "event".into()]));
    let mut bytes = Vec::new();
    let mut csv = AgentCsv::new(meta, 1, &mut bytes).unwrap();
    for k in 0..3 {
        csv.record(k, node.agent(), false, k == 2).unwrap();
        node.advance().unwrap();
    }
    csv.finish().unwrap();
    let t = read_csv(&meta, 1, bytes.as_slice()).unwrap();
    assert_eq!(t.ks, vec![0, 1, 2]);
    // Every row's heading and speed give its p's velocity components.
    for r in 0..3 {
        let p = t.p_at(r);
        let (h, v) = (
            t.extra_named(r, "theta").unwrap(),
            t.extra_named(r, "speed").unwrap(),
        );
        assert!((v * h.cos() - p[1]).abs() < 1e-12);
        assert!((v * h.sin() - p[3]).abs() < 1e-12);
    }
}
