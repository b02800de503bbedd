//! Stress inputs that must be rejected, each with the error that names why: too few or
//! colinear leaders, no (PSD) stress, a singular Ω_ff, bad edges, leaders and shapes,
//! non-finite values, and explicit matrices that fail a condition.

use super::*;
use crate::stress::problem::{equilibrium_matrix, omega_from_weights, NULL_SPACE_TOL};

#[test]
fn too_few_leaders() {
    let (p, edges, _) = case2();
    let err = design_stress(&p, &edges, &[0, 1]).unwrap_err();
    assert_eq!(
        err,
        StressError::TooFewLeaders {
            leaders: 2,
            needed: 3
        }
    );
    assert_eq!(
        err.to_string(),
        "Assumption 1 needs at least dp+1 = 3 leaders, found 2"
    );
    assert_eq!(check_leaders_span(&p, &[0, 1]), Err(err));
}

#[test]
fn colinear_leaders() {
    let (p, edges, _) = case2();
    // Agents 2, 3, 4 (1-based) all lie on y = −1.
    let err = design_stress(&p, &edges, &[1, 2, 3]).unwrap_err();
    assert_eq!(err, StressError::LeadersNotSpanning { rank: 2, needed: 3 });
    assert!(
        err.to_string()
            .contains("do not affinely span R^2 (rank of [P_l 1] is 2, needs 3)"),
        "{err}"
    );
    assert_eq!(check_leaders_span(&p, &[0, 1, 2]), Ok(()));
}

#[test]
fn no_stress() {
    let (p, mut edges, leaders) = case2();
    edges.remove(4); // (2, 6), 1-based
    assert_eq!(
        design_stress(&p, &edges, &leaders).unwrap_err(),
        StressError::NoStress
    );
    // A tree (path 1-2-...-7) never has a nonzero stress.
    let path: Vec<(usize, usize)> = (0..6).map(|i| (i, i + 1)).collect();
    assert_eq!(
        design_stress(&p, &path, &leaders).unwrap_err(),
        StressError::NoStress
    );
}

#[test]
fn only_indefinite_stress() {
    // Wheel in the plane: hub 4 at the centre of the square rim 0-1-2-3, joined to all
    // four rim vertices. Its only equilibrium stress (k = 1) is w = −1 on the rim edges
    // and +2 on the spokes (at (1, 1): −1·(2, 0) − 1·(0, 2) + 2·(1, 1) = 0), up to scale.
    // With xᵀΩx = Σ_e w_e (x_i − x_j)², x = (1, −1, 1, −1, 0) gives 4·(−1)·4 + 4·2·1 = −8
    // < 0, and x = e_4 gives −4·2 < 0 for −Ω: both signs are indefinite, so no PSD stress
    // of rank n − d − 1 = 2 exists although a stress does.
    #[rustfmt::skip]
    let wheel = DMatrix::from_row_slice(5, 2, &[
        1.0, 1.0,  -1.0, 1.0,  -1.0, -1.0,  1.0, -1.0,  0.0, 0.0,
    ]);
    let edges = vec![
        (0, 1),
        (1, 2),
        (2, 3),
        (3, 0),
        (0, 4),
        (1, 4),
        (2, 4),
        (3, 4),
    ];
    let k = sdp::null_space(&equilibrium_matrix(&wheel, &edges), NULL_SPACE_TOL).unwrap();
    assert_eq!(k.ncols(), 1, "the wheel has a unique stress");
    let err = design_stress(&wheel, &edges, &[0, 1, 2]).unwrap_err();
    eprintln!("{err}");
    match err {
        StressError::NoPsdStress {
            best_lambda,
            expected_rank,
        } => {
            assert_eq!(expected_rank, 2);
            assert!(best_lambda < -1e-3, "best λ = {best_lambda}");
        }
        other => panic!("expected NoPsdStress, got {other}"),
    }
    // The stress itself is as described: check_stress on it fails only on PSD-ness.
    let w: Vec<f64> = [-1.0, -1.0, -1.0, -1.0, 2.0, 2.0, 2.0, 2.0].to_vec();
    let omega = omega_from_weights(5, &edges, &w);
    assert!((&omega * pbar(&wheel)).amax() < 1e-12);
    for sign in [1.0, -1.0] {
        let err = check_stress(&(&omega * sign), &wheel, &edges, &[0, 1, 2]).unwrap_err();
        assert!(matches!(err, StressError::NotPsd { .. }), "{err}");
    }
}

#[test]
fn singular_omega_ff() {
    // (a) check_stress does not check Assumption 1. With only leaders 1, 2 (1-based) of
    // Case 2 there is an affine motion of the plane fixing p_1 and p_2 (reflection /
    // shear about their line); it lies in ker Ω = range([P 1]) and vanishes on the
    // leaders, so its follower part is a null vector of Ω_ff.
    let (p, edges, leaders) = case2();
    let d = design_stress(&p, &edges, &leaders).unwrap();
    let err = check_stress(&d.omega(), &p, &edges, &[0, 1]).unwrap_err();
    match err {
        StressError::SingularOmegaFf { min_eig, .. } => assert!(min_eig.abs() < 1e-12),
        other => panic!("expected SingularOmegaFf, got {other}"),
    }
    // (b) design_stress: leaders 0, 1, 3 nearly colinear (agent 3 sits 1e-7 off the
    // edge 0–1 of the outer triangle). They pass the 1e-9 rank test of Assumption 1,
    // but the near-affine motion fixing them makes λ_min(Ω_ff) of order (1e-7)²·λ_max(Ω)
    // or below (≈ 5e-16 here).
    #[rustfmt::skip]
    let p = DMatrix::from_row_slice(6, 2, &[
        0.0, 0.0,  4.0, 0.0,  0.0, 4.0,  2.0, 1e-7,  1.0, 1.0,  2.0, 1.5,
    ]);
    let edges = vec![
        (0, 1),
        (0, 2),
        (1, 2),
        (0, 3),
        (1, 3),
        (2, 3),
        (0, 4),
        (2, 4),
        (3, 4),
        (2, 5),
        (3, 5),
        (1, 5),
    ];
    assert_eq!(check_leaders_span(&p, &[0, 1, 3]), Ok(()));
    let err = design_stress(&p, &edges, &[0, 1, 3]).unwrap_err();
    assert!(matches!(err, StressError::SingularOmegaFf { .. }), "{err}");
    eprintln!("{err}");
    // With a well-spread leader set the same formation is fine.
    let d = design_stress(&p, &edges, &[0, 1, 2]).expect("well-spread leaders");
    assert_valid(&d, &p, &edges, &[0, 1, 2]);
}

#[test]
fn bad_edges() {
    let (p, edges, leaders) = case2();
    let mut dup = edges.clone();
    dup.push((1, 0)); // reversed (1, 2), 1-based
    assert_eq!(
        design_stress(&p, &dup, &leaders).unwrap_err(),
        StressError::BadEdge {
            index: 9,
            edge: (1, 0),
            reason: EdgeFault::Duplicate { first: 0 }
        }
    );
    let mut self_loop = edges.clone();
    self_loop.insert(3, (2, 2));
    let err = design_stress(&p, &self_loop, &leaders).unwrap_err();
    assert_eq!(
        err,
        StressError::BadEdge {
            index: 3,
            edge: (2, 2),
            reason: EdgeFault::SelfLoop
        }
    );
    assert_eq!(
        err.to_string(),
        "edges[3] = (2, 2) (0-based agents) is invalid: self-loop"
    );
    let mut out = edges.clone();
    out[5] = (0, 7);
    assert_eq!(
        check_stress(&DMatrix::zeros(7, 7), &p, &out, &leaders).unwrap_err(),
        StressError::BadEdge {
            index: 5,
            edge: (0, 7),
            reason: EdgeFault::OutOfRange { n: 7 }
        }
    );
}

#[test]
fn bad_leaders_and_shapes() {
    let (p, edges, _) = case2();
    assert_eq!(
        design_stress(&p, &edges, &[0, 1, 1]).unwrap_err(),
        StressError::BadLeader {
            index: 2,
            agent: 1,
            reason: LeaderFault::Duplicate { first: 1 }
        }
    );
    assert_eq!(
        check_leaders_span(&p, &[0, 9, 1]).unwrap_err(),
        StressError::BadLeader {
            index: 1,
            agent: 9,
            reason: LeaderFault::OutOfRange { n: 7 }
        }
    );
    let err = check_stress(&DMatrix::zeros(6, 7), &p, &edges, &[0, 1, 2]).unwrap_err();
    assert!(matches!(err, StressError::ShapeMismatch { .. }), "{err}");
    let err = design_stress(&DMatrix::zeros(0, 2), &[], &[]).unwrap_err();
    assert!(matches!(err, StressError::ShapeMismatch { .. }), "{err}");
    let err = design_stress(&DMatrix::zeros(3, 0), &[], &[]).unwrap_err();
    assert!(matches!(err, StressError::ShapeMismatch { .. }), "{err}");
}

#[test]
fn non_finite() {
    let (mut p, edges, leaders) = case2();
    p[(4, 1)] = f64::NAN;
    assert_eq!(
        design_stress(&p, &edges, &leaders).unwrap_err(),
        StressError::NonFinite {
            what: "positions",
            row: 4,
            col: 1
        }
    );
    let (p, edges, leaders) = case2();
    let mut omega = design_stress(&p, &edges, &leaders).unwrap().omega();
    omega[(2, 3)] = f64::INFINITY;
    assert_eq!(
        check_stress(&omega, &p, &edges, &leaders).unwrap_err(),
        StressError::NonFinite {
            what: "omega",
            row: 2,
            col: 3
        }
    );
}

#[test]
fn check_stress_rejections() {
    let (p, edges, leaders) = case2();
    let d = design_stress(&p, &edges, &leaders).unwrap();
    // Off-edge entry (1-based (1,3) is not an edge), kept symmetric and row sums zero.
    let mut off = d.omega();
    for (i, j, v) in [(0, 2, 0.1), (2, 0, 0.1), (0, 0, -0.1), (2, 2, -0.1)] {
        off[(i, j)] += v;
    }
    assert!(matches!(
        check_stress(&off, &p, &edges, &leaders).unwrap_err(),
        StressError::NonzeroOffEdge { i: 0, j: 2, .. }
    ));
    // −Ω is an equilibrium stress but not PSD.
    let neg = -&d.omega();
    assert!(matches!(
        check_stress(&neg, &p, &edges, &leaders).unwrap_err(),
        StressError::NotPsd { .. }
    ));
    // Ω = 0 is an equilibrium stress of rank 0; its Ω_ff is singular, which is
    // reported first (the followers cannot be localized).
    assert!(matches!(
        check_stress(&DMatrix::zeros(7, 7), &p, &edges, &leaders).unwrap_err(),
        StressError::SingularOmegaFf { .. }
    ));
    // Scaling and translating keep Ω valid.
    let moved = p.map(|v| 1000.0 * v + 5.0);
    check_stress(&(&d.omega() * 3.0), &moved, &edges, &leaders).expect("scaled Ω, moved P");
}
