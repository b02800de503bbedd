//! Tests of the local stress method (`local.rs`) and of the sparse checks (`sparse.rs`):
//! validity of the local design on generated formations and grids, the errors of graphs
//! that cannot work, agreement of the sparse and dense checks, and a 1000-agent run that
//! prints its time (no timing assertion).

use super::super::{
    check_stress, check_stress_weights, design_stress, stacked_formation, DENSE_MAX_AGENTS,
    SPECTRUM_FEW,
};
use super::*;
use std::time::Instant;

/// Every property of a valid design, checked densely (moderate n).
fn assert_valid_dense(d: &StressDesign, positions: &DMatrix<f64>, leaders: &[usize]) {
    let (n, dp) = positions.shape();
    let omega = d.omega();
    let mut pbar = DMatrix::from_element(n, dp + 1, 1.0);
    pbar.view_mut((0, 0), (n, dp)).copy_from(positions);
    let residual = (&omega * &pbar).amax() / omega.amax();
    assert!(residual < 1e-9, "‖Ω·P̄‖ = {residual:e}");
    let wnorm: f64 = d.weights.iter().map(|w| w * w).sum::<f64>().sqrt();
    assert!((wnorm - 1.0).abs() < 1e-12, "‖w‖ = {wnorm}");
    let values = sdp::sym_eigenvalues(&omega).unwrap();
    let lmax = values[n - 1];
    assert!(values[0] > -1e-9 * lmax, "λ_min = {}", values[0]);
    assert!(values[dp] < 1e-9 * lmax && values[dp + 1] > 1e-9 * lmax);
    let f: Vec<usize> = (0..n).filter(|i| !leaders.contains(i)).collect();
    let ff = DMatrix::from_fn(f.len(), f.len(), |a, b| omega[(f[a], f[b])]);
    assert!(sdp::sym_eigenvalues(&ff).unwrap()[0] > 1e-9 * lmax);
    assert_eq!(d.rank, n - dp - 1);
}

/// A jittered k×k grid in the plane, each point joined to those at grid distance ≤ 2
/// (a grid triangulated by one diagonal per square has only indefinite wheel stresses
/// locally, and the king's graph only K4 stresses that leave f(x) + g(y) motions), with the three corners (0,0), (k−1,0), (0,k−1) as leaders.
fn grid(k: usize) -> (DMatrix<f64>, Vec<(usize, usize)>, Vec<usize>) {
    let n = k * k;
    let id = |x: usize, y: usize| y * k + x;
    let p = DMatrix::from_fn(n, 2, |i, c| {
        let (x, y) = ((i % k) as f64, (i / k) as f64);
        let jitter = 0.1 * (((i * 7 + c * 13) % 11) as f64 / 11.0 - 0.5);
        if c == 0 {
            x + jitter
        } else {
            y + jitter
        }
    });
    let mut edges = Vec::new();
    for i in 0..n {
        for j in (i + 1)..n {
            let (dx, dy) = ((i % k).abs_diff(j % k), (i / k).abs_diff(j / k));
            if dx * dx + dy * dy <= 4 {
                edges.push((i, j));
            }
        }
    }
    (p, edges, vec![id(0, 0), id(k - 1, 0), id(0, k - 1)])
}

#[test]
fn local_design_is_valid_on_stacked_formations() {
    for dp in [2, 3] {
        for n in [12, 40] {
            let (p, edges) = stacked_formation(n, dp, 11);
            let leaders: Vec<usize> = (0..=dp).collect();
            let d = design_stress_local(&p, &edges, &leaders)
                .unwrap_or_else(|e| panic!("n = {n}, dp = {dp}: {e}"));
            assert_valid_dense(&d, &p, &leaders);
            check_stress(&d.omega(), &p, &edges, &leaders).expect("passes check_stress");
            check_stress_weights(&d.weights, &p, &edges, &leaders).expect("passes as weights");
        }
    }
}

#[test]
fn local_design_is_valid_on_a_grid() {
    let (p, edges, leaders) = grid(7);
    let d = design_stress_local(&p, &edges, &leaders).expect("grid design");
    assert_valid_dense(&d, &p, &leaders);
    // Determinism: the same bits twice.
    let again = design_stress_local(&p, &edges, &leaders).unwrap();
    assert_eq!(d.weights, again.weights);
    // Larger grid: sparse path (n > DENSE_MAX_AGENTS), still valid when checked densely.
    let (p, edges, leaders) = grid(10);
    let d = design_stress_local(&p, &edges, &leaders).expect("10×10 grid design");
    assert!(!d.spectrum_complete);
    assert_valid_dense(&d, &p, &leaders);
}

#[test]
fn graphs_the_local_method_rejects() {
    // A path (a tree): no neighbourhood has a stress.
    let p = DMatrix::from_fn(6, 2, |i, c| if c == 0 { i as f64 } else { (i * i) as f64 });
    let path: Vec<(usize, usize)> = (0..5).map(|i| (i, i + 1)).collect();
    let err = design_stress_local(&p, &path, &[0, 1, 2]).unwrap_err();
    assert!(
        matches!(err, StressError::NoLocalStress { agents: 6 }),
        "{err}"
    );
    // A follower with a single neighbour hanging off a valid formation.
    let (mut p, mut edges) = stacked_formation(12, 2, 3);
    p = p.insert_row(12, 0.0);
    p[(12, 0)] = 0.3;
    p[(12, 1)] = -0.7;
    edges.push((5, 12));
    let err = design_stress_local(&p, &edges, &[0, 1, 2]).unwrap_err();
    match &err {
        StressError::UnstressedAgents { count: 1, first } => assert_eq!(first, &vec![12]),
        other => panic!("expected UnstressedAgents, got {other}"),
    }
    eprintln!("{err}");
}

#[test]
fn sparse_checks_agree_with_dense() {
    let n = DENSE_MAX_AGENTS + 20;
    let (p, edges) = stacked_formation(n, 2, 5);
    let leaders = [0, 1, 2];
    let d = design_stress(&p, &edges, &leaders).unwrap(); // SDP: dense spectra
    assert!(d.spectrum_complete);
    let s = check_stress_weights(&d.weights, &p, &edges, &leaders).unwrap(); // sparse
    assert!(!s.spectrum_complete);
    assert_eq!(s.rank, d.rank);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-7 * d.lambda_max();
    assert!(close(s.lambda_max(), d.lambda_max()));
    let few = SPECTRUM_FEW;
    for k in 0..few {
        // Smallest nontrivial of Ω, smallest and largest of Ω_ff.
        assert!(
            close(s.eigenvalues[3 + k], d.eigenvalues[3 + k]),
            "λ_{k}(Ω)"
        );
        assert!(close(s.omega_ff_eigenvalues[k], d.omega_ff_eigenvalues[k]));
        let (sl, dl) = (s.omega_ff_eigenvalues.len(), d.omega_ff_eigenvalues.len());
        assert!(close(
            s.omega_ff_eigenvalues[sl - 1 - k],
            d.omega_ff_eigenvalues[dl - 1 - k]
        ));
    }
    for k in 0..3 {
        assert!(s.eigenvalues[k].abs() < 1e-9 * d.lambda_max());
    }
    // The same errors: −Ω (not PSD), a zeroed agent (Ω_ff singular), an off-equilibrium Ω.
    let neg: Vec<f64> = d.weights.iter().map(|w| -w).collect();
    assert!(matches!(
        check_stress_weights(&neg, &p, &edges, &leaders).unwrap_err(),
        StressError::NotPsd { .. }
    ));
    let mut zeroed = d.omega();
    let v = 40;
    for u in 0..n {
        if u != v {
            zeroed[(u, u)] += zeroed[(u, v)];
            zeroed[(u, v)] = 0.0;
            zeroed[(v, u)] = 0.0;
        }
    }
    zeroed[(v, v)] = 0.0;
    let w: Vec<f64> = edges.iter().map(|&(i, j)| -zeroed[(i, j)]).collect();
    let err = check_stress_weights(&w, &p, &edges, &leaders).unwrap_err();
    assert!(matches!(err, StressError::NotEquilibrium { .. }), "{err}");
    let mut bent = d.weights.clone();
    bent[7] *= 1.01;
    assert!(matches!(
        check_stress_weights(&bent, &p, &edges, &leaders).unwrap_err(),
        StressError::NotEquilibrium { .. }
    ));
    // Leaders that cannot localize (two leaders): Ω_ff singular, as in the dense check.
    let err = check_stress_weights(&d.weights, &p, &edges, &[0, 1]).unwrap_err();
    assert!(matches!(err, StressError::SingularOmegaFf { .. }), "{err}");
    // A wrong number of weights.
    assert!(matches!(
        check_stress_weights(&d.weights[1..], &p, &edges, &leaders).unwrap_err(),
        StressError::WeightCount { .. }
    ));
}

#[test]
fn thousand_agents() {
    for dp in [2, 3] {
        let (p, edges) = stacked_formation(1000, dp, 7);
        let leaders: Vec<usize> = (0..=dp).collect();
        let start = Instant::now();
        let d =
            design_stress_local(&p, &edges, &leaders).unwrap_or_else(|e| panic!("dp = {dp}: {e}"));
        let design = start.elapsed();
        let start = Instant::now();
        let c = check_stress_weights(&d.weights, &p, &edges, &leaders).expect("valid");
        let check = start.elapsed();
        assert_eq!(c.rank, 1000 - dp - 1);
        eprintln!(
            "n = 1000, dp = {dp}, |E| = {}: local design (incl. sparse check) {design:.3?}, \
             sparse check alone {check:.3?}; λ(Ω) {:?}, λ(Ω_ff) {:?}, cond(Ω_ff) = {:.3e}",
            edges.len(),
            d.eigenvalues,
            d.omega_ff_eigenvalues,
            d.omega_ff_condition().unwrap_or(f64::NAN)
        );
    }
}
