//! Slices made from the paper's cases: they pass every check, carry the design, and
//! travel over the wire; bad ones are rejected, naming the field.

use std::path::Path;

use control::plant::PlantModel;
use control::slice::{check, matrix, neighbours};
use control::trigger::{Periodic, TriggerRule};
use wire::{decode_slice, encode, SliceError, Spec, WireError};

use super::*;

fn load(name: &str) -> Swarm {
    let path = format!("{}/../configs/{name}", env!("CARGO_MANIFEST_DIR"));
    Swarm::load(Path::new(&path)).unwrap()
}

#[test]
fn slices_of_a_valid_swarm_check() {
    let swarm = load("case1-state.toml");
    for i in 0..swarm.n {
        let s = slice_of(&swarm, i);
        s.check().unwrap();
        check(&s).unwrap();
        assert_eq!(matrix(&s.a), swarm.system.a);
        assert_eq!(neighbours(&s), swarm.neighbours[i]);
    }
}

#[test]
fn bad_slices_are_rejected() {
    let good = slice_of(&load("case1-state.toml"), 4);
    let mut s = good.clone();
    s.k_gain.data.pop();
    assert!(matches!(s.check(), Err(SliceError::Length { .. })));
    let mut s = good.clone();
    s.p0[0] = f64::NAN;
    assert_eq!(s.check(), Err(SliceError::NonFinite("p0")));
    let mut s = good.clone();
    s.neighbours.reverse();
    assert!(matches!(
        s.check(),
        Err(SliceError::Invalid {
            field: "neighbours",
            ..
        })
    ));
    let mut s = good.clone();
    s.d0 = 1.0;
    assert!(s.check().is_err());
    let mut s = good.clone();
    s.rule = TriggerRule::Periodic(Periodic { period: 1 }).spec();
    s.rule.params[0].1 = 0.0;
    assert!(s.check().is_ok(), "the shapes are fine");
    assert!(check(&s)
        .unwrap_err()
        .to_string()
        .starts_with("slice.rule: trigger.period"));
    let mut s = good.clone();
    s.rule = Spec::named("sometimes");
    assert!(check(&s).is_err());
    let mut s = good.clone();
    s.id = 11;
    assert!(s.check().is_err());
    // Case 1's plant is not the double integrator a unicycle is linearized to.
    let mut s = good;
    s.plant = Spec {
        name: "unicycle".into(),
        params: vec![("min_speed".into(), 0.1)],
    };
    assert!(check(&s)
        .unwrap_err()
        .to_string()
        .starts_with("slice.plant: model"));
}

#[test]
fn slice_round_trip_and_rejects_bad_values() {
    let swarm = load("case2-output.toml");
    let s = slice_of(&swarm, 6);
    assert_eq!(decode_slice(&encode(&s)).unwrap(), s);
    let mut bad = s.clone();
    bad.f_gain = None;
    assert!(matches!(
        decode_slice(&encode(&bad)),
        Err(WireError::Invalid(_))
    ));
    let mut bad = s.clone();
    bad.a.data[0] = f64::INFINITY;
    assert!(decode_slice(&encode(&bad)).is_err());
    // A unicycle slice travels, and its minimum speed is checked when it is built.
    let mut uni = s;
    uni.plant = Spec {
        name: "unicycle".into(),
        params: vec![("min_speed".into(), 0.1)],
    };
    let back = decode_slice(&encode(&uni)).unwrap();
    assert_eq!(back, uni);
    check(&back).unwrap();
    uni.plant.params[0].1 = -1.0;
    let back = decode_slice(&encode(&uni)).unwrap();
    assert!(check(&back).is_err());
    assert!(PlantModel::from_spec(&back.plant, &matrix(&back.a), &matrix(&back.b)).is_err());
}

#[test]
fn the_reference_runs_the_slices_on_the_schedule() {
    let swarm = load("case1-state.toml");
    let plan = &swarm.plans("nominal,rotation").unwrap()[0];
    let sched = schedule(&swarm, plan).unwrap();
    assert_eq!(sched.segments.len(), 2);
    assert_eq!(sched.segments[1].start_step, swarm.steps);
    assert_eq!(sched.segments[0].targets.len(), 4);
    let mut sim = reference(&swarm, plan).unwrap();
    while !sim.done() {
        sim.step().unwrap();
    }
    assert_eq!(sim.k, 2 * swarm.steps);
    assert!(sim.outcomes().iter().all(|o| !o.events.is_empty()));
}
