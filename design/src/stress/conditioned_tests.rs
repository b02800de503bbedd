//! Tests of the conditioned stress on stacked triangulations, whose agents are 4-cliques.

use nalgebra::DMatrix;

use super::super::{design_stress_local, StressMethod};
use super::*;

/// The stacked triangulation of `stacked_formation` (every agent a (d + 2)-clique with
/// the simplex it was put in) with its corner simplex and every tenth agent as leaders.
fn stacked(n: usize, seed: u64) -> (DMatrix<f64>, Vec<(usize, usize)>, Vec<usize>) {
    let (p, edges) = super::super::stacked_formation(n, 2, seed);
    let leaders = (0..n).filter(|&i| i < 3 || i % 10 == 5).collect();
    (p, edges, leaders)
}

#[test]
fn conditions_better_than_the_local_method_and_passes_the_checks() {
    let (p, edges, leaders) = stacked(300, 1);
    let local = design_stress_local(&p, &edges, &leaders).unwrap();
    let (design, conditioning) = design_stress_conditioned(&p, &edges, &leaders).unwrap();
    let conditioning = conditioning.expect("followers to condition");
    let (c_local, c_cond) = (
        local.omega_ff_condition().unwrap(),
        design.omega_ff_condition().unwrap(),
    );
    assert!(
        c_cond < 0.7 * c_local,
        "conditioned {c_cond} against local {c_local} ({conditioning:?})"
    );
    // The figure reported is the one the final check finds, up to Lanczos accuracy.
    assert!(
        (conditioning.condition / c_cond - 1.0).abs() < 0.05,
        "{conditioning:?} {c_cond}"
    );
    assert!(conditioning.condition < conditioning.initial_condition);
    assert_eq!(
        conditioning.neighbourhood_terms, 0,
        "every agent is in a clique"
    );
    let norm: f64 = design.weights.iter().map(|w| w * w).sum::<f64>().sqrt();
    assert!((norm - 1.0).abs() < 1e-12);
    assert_eq!(design.rank, p.nrows() - 3);
}

#[test]
fn deterministic_and_chosen_by_auto_above_the_sdp_size() {
    let (p, edges, leaders) = stacked(80, 2);
    let a = design_stress_conditioned(&p, &edges, &leaders).unwrap().0;
    let b = design_stress_conditioned(&p, &edges, &leaders).unwrap().0;
    assert_eq!(a.weights, b.weights);
    assert_eq!(StressMethod::Auto.for_agents(61), StressMethod::Conditioned);
    assert_eq!(
        StressMethod::named("conditioned"),
        Some(StressMethod::Conditioned)
    );
    let via =
        super::super::design_stress_with(StressMethod::Conditioned, &p, &edges, &leaders).unwrap();
    assert_eq!(via.weights, a.weights);
    assert!(via.conditioning.is_some());
}

#[test]
fn agents_outside_every_clique_get_their_neighbourhood_stress() {
    // Agent 40's edges to two of its simplex's vertices removed, and edges to other
    // agents near it added: it is in no 4-clique any more, and the neighbourhood SDP
    // has to cover it (or the design must fail with the local method's error).
    let (p, mut edges, leaders) = stacked(80, 3);
    let v = 40;
    let mut near: Vec<usize> = (0..p.nrows()).filter(|&u| u != v).collect();
    let dist = |u: usize| (p.row(u) - p.row(v)).norm();
    near.sort_by(|&a, &b| dist(a).total_cmp(&dist(b)));
    let simplex: Vec<usize> = edges
        .iter()
        .filter(|&&(i, j)| j == v && i < v)
        .map(|&(i, _)| i)
        .collect();
    edges.retain(|&(i, j)| !(j == v && simplex[..2].contains(&i)));
    for &u in near.iter().take(6) {
        let e = (u.min(v), u.max(v));
        if !edges.contains(&e) {
            edges.push(e);
        }
    }
    match design_stress_conditioned(&p, &edges, &leaders) {
        Ok((design, Some(c))) => {
            assert!(c.neighbourhood_terms > 0, "{c:?}");
            assert_eq!(design.rank, p.nrows() - 3);
        }
        Ok((_, None)) => panic!("no conditioning"),
        Err(e) => assert!(matches!(e, StressError::LocalStressFails { .. }), "{e}"),
    }
}
