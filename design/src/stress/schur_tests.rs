//! Tests of the closed-form clique stresses on known formations and of the anchored
//! check of `schur.rs` against the full Schur complement, down to condition numbers of
//! 10⁵ and up from a generated formation with many leaders (issue 21.5).

use nalgebra::DMatrix;

use super::super::cliques::{adjacency, clique_terms};
use super::super::problem::{centered, diagonal_of, normalized, range_of, CHECK_TOL};
use super::super::sparse::{evaluate, SymSparse};
use super::super::{check_stress_weights, design_stress_with, StressError, StressMethod};
use super::*;
use crate::generate::{generate, GenerateOptions};

/// The closed-form terms of a formation: (pc, the terms, their weights at c = 1).
fn clique_weights(
    p: &DMatrix<f64>,
    edges: &[(usize, usize)],
    c: impl Fn(usize, &[usize]) -> f64,
) -> Vec<f64> {
    let (pc, _) = centered(&normalized(p));
    let adj = adjacency(p.nrows(), edges);
    let (terms, _) = clique_terms(&pc, &adj, 1_000_000).unwrap();
    let mut w = vec![0.0; edges.len()];
    for (t, term) in terms.iter().enumerate() {
        for &(e, x) in &term.entries {
            w[e] += c(t, &term.agents) * x;
        }
    }
    w
}

/// Both sparse rank tests on the weights: the anchored one (`None` if undecided) and
/// the full complement.
fn both_ranks(
    p: &DMatrix<f64>,
    edges: &[(usize, usize)],
    leaders: &[usize],
    w: &[f64],
) -> (
    Result<Option<usize>, StressError>,
    Result<usize, StressError>,
) {
    let n = p.nrows();
    let diag = diagonal_of(n, edges, w);
    let omega = SymSparse::stress(edges, w, &diag);
    let followers: Vec<usize> = (0..n).filter(|i| !leaders.contains(i)).collect();
    let top = super::super::lanczos::lanczos(n, |x| omega.apply(x), |_| {}).unwrap();
    let tol = CHECK_TOL * top.last().unwrap().abs();
    let factor = omega.principal(&followers).cholesky(0.0);
    let anchored = anchored_rank(&omega, leaders, &range_of(p), tol);
    let full = match factor {
        Some(f) => full_rank(&omega, &followers, leaders, Some(&f), tol, top[0]),
        // Ω_ff not positive definite: what the whole sparse check says.
        None => evaluate(&omega, &followers, &range_of(p), n - p.ncols() - 1).map(|c| c.rank),
    };
    (anchored, full)
}

/// A regular hexagon (unit circumradius) with its centre (agent 6), joined as the six
/// 4-cliques {centre, i, i+1, i+2}: spokes, rim and short diagonals.
fn hexagon() -> (DMatrix<f64>, Vec<(usize, usize)>) {
    let mut p = DMatrix::zeros(7, 2);
    for i in 0..6 {
        let a = std::f64::consts::PI / 3.0 * i as f64;
        p[(i, 0)] = a.cos();
        p[(i, 1)] = a.sin();
    }
    let mut edges = Vec::new();
    for i in 0..6 {
        edges.push((i, 6));
        edges.push((i.min((i + 1) % 6), i.max((i + 1) % 6)));
        edges.push((i.min((i + 2) % 6), i.max((i + 2) % 6)));
    }
    (p, edges)
}

#[test]
fn hexagon_clique_sum_is_the_known_stress_psd_with_the_affine_kernel() {
    let (p, edges) = hexagon();
    let w = clique_weights(&p, &edges, |_, _| 1.0);
    // By hand: the graph's 4-cliques are the six fans {i, i+1, i+2, c}, with the
    // dependency p_i − p_{i+1} + p_{i+2} − p_c = 0, b = (1, −1, 1, −1)/2, and the two
    // triangles with the centre {0, 2, 4, c}, {1, 3, 5, c}: p_0 + p_2 + p_4 − 3p_c = 0,
    // b = (1, 1, 1, −3)/√12. A term puts −b_x b_y on each edge of its clique: rim edges
    // (i, i+1) get 1/4 + 1/4 (two fans), short diagonals (i, i+2) −1/4 − 1/12 (one fan,
    // one triangle), spokes 1/4 − 1/4 + 1/4 + 3/12 (three fans, one triangle). This is
    // an equilibrium: at p_0, ½·(2p_0 − p_0) − ⅓·(2p_0 + p_0) + ½·p_0 = 0.
    for (&(i, j), &wij) in edges.iter().zip(&w) {
        let known = if j == 6 || j - i == 1 || j - i == 5 {
            0.5
        } else {
            -1.0 / 3.0
        };
        assert!(
            (wij - known).abs() < 1e-12,
            "edge ({i}, {j}): {wij} vs {known}"
        );
    }
    // PSD of rank n − d − 1 = 4 with the affine kernel, Ω_ff ≻ 0 for three leaders.
    let d = check_stress_weights(&w, &p, &edges, &[0, 2, 4]).expect("a valid stress");
    assert_eq!(d.rank, 4);
    assert!(
        d.eigenvalues[0] > -1e-12 && d.eigenvalues[3] > 1e-3,
        "{:?}",
        d.eigenvalues
    );
    // The check catches a bad one: one weight off breaks the equilibrium; the negated
    // stress is not PSD.
    let mut bad = w.clone();
    bad[0] += 0.1;
    assert!(matches!(
        check_stress_weights(&bad, &p, &edges, &[0, 2, 4]),
        Err(StressError::NotEquilibrium { .. })
    ));
    let neg: Vec<f64> = w.iter().map(|x| -x).collect();
    assert!(matches!(
        check_stress_weights(&neg, &p, &edges, &[0, 2, 4]),
        Err(StressError::NotPsd { .. })
    ));
}

#[test]
fn square_with_diagonals_is_its_unique_stress() {
    let p = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 2.0, 0.0, 2.0, 2.0, 0.0, 2.0]);
    let edges = vec![(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
    let w = clique_weights(&p, &edges, |_, _| 1.0);
    // b = (1, −1, 1, −1)/2: sides +1/4, diagonals −1/4.
    let known = [0.25, -0.25, 0.25, 0.25, -0.25, 0.25];
    for (x, k) in w.iter().zip(known) {
        assert!((x - k).abs() < 1e-12, "{w:?}");
    }
    let d = check_stress_weights(&w, &p, &edges, &[0, 1, 2]).unwrap();
    assert_eq!(d.rank, 1);
}

/// A generated 300-agent Delaunay formation with 80 leaders (enough for the anchored test).
fn generated() -> (DMatrix<f64>, Vec<(usize, usize)>, Vec<usize>) {
    let o = GenerateOptions {
        leaders: 80,
        seed: 5,
        ..GenerateOptions::new(300, 2)
    };
    let g = generate(&o).unwrap();
    (g.positions, g.edges, (0..80).collect())
}

#[test]
fn a_generated_formation_designed_by_the_new_path_passes_and_both_tests_agree() {
    let (p, edges, leaders) = generated();
    let d = design_stress_with(StressMethod::Auto, &p, &edges, &leaders).expect("designs");
    assert_eq!(d.rank, 300 - 3);
    assert!(
        d.conditioning.is_some(),
        "auto picks the conditioned method at 300"
    );
    let (anchored, full) = both_ranks(&p, &edges, &leaders, &d.weights);
    assert_eq!(anchored.unwrap(), Some(297));
    assert_eq!(full.unwrap(), 297);
    let w = &d.weights;
    let diag = diagonal_of(300, &edges, w);
    let followers: Vec<usize> = (0..300).filter(|i| !leaders.contains(i)).collect();
    let omega = SymSparse::stress(&edges, w, &diag);
    let check = evaluate(&omega, &followers, &range_of(&p), 297).unwrap();
    assert_eq!(check.rank, 297);
}

#[test]
fn condition_numbers_of_1e5_stay_correct_and_bad_stresses_are_caught() {
    let (p, edges, leaders) = generated();
    // The clique terms of the left half of the formation weighted 10⁻⁵: still a PSD
    // stress with the affine kernel, but cond(Ω_ff) ~ 10⁵.
    let soft = p.clone();
    let spread = move |_: usize, agents: &[usize]| {
        if soft[(agents[0], 0)] < 0.0 {
            1e-5
        } else {
            1.0
        }
    };
    let w = clique_weights(&p, &edges, &spread);
    let d = check_stress_weights(&w, &p, &edges, &leaders).expect("valid at cond ~1e5");
    let cond = d.omega_ff_condition().unwrap();
    eprintln!("cond(Ω_ff) = {cond:.3e}");
    assert!(cond > 1e4, "{cond}");
    let (anchored, full) = both_ranks(&p, &edges, &leaders, &w);
    assert_eq!(anchored.unwrap(), Some(297));
    assert_eq!(full.unwrap(), 297);

    // One clique term of the soft half negated at 10⁻³ (a hundred times its
    // neighbours, a thousandth of the stiff half): not PSD, and the checks say so.
    let bad = clique_weights(&p, &edges, |t, a| {
        if t > 100 && p[(a[0], 0)] < -1.0 && p[(a[0], 0)] > -2.0 && p[(a[0], 1)].abs() < 1.0 {
            -1e-3
        } else {
            spread(t, a)
        }
    });
    let (anchored, full) = both_ranks(&p, &edges, &leaders, &bad);
    assert!(matches!(full, Err(StressError::NotPsd { .. })), "{full:?}");
    assert!(
        matches!(anchored, Err(StressError::NotPsd { .. }) | Ok(None)),
        "{anchored:?}"
    );
    assert!(matches!(
        check_stress_weights(&bad, &p, &edges, &leaders),
        Err(StressError::NotPsd { .. })
    ));
    // Too few terms for the kernel: the first tenth of the cliques leaves agents free.
    let few = clique_weights(&p, &edges, |t, _| if t < 50 { 1.0 } else { 0.0 });
    assert!(check_stress_weights(&few, &p, &edges, &leaders).is_err());
}

#[test]
fn at_condition_1e5_the_sparse_spectrum_and_rank_match_the_dense_ones() {
    // The soft-half stress of the test above (cond(Ω_ff) ~ 10⁵), checked by the sparse
    // path (n = 300 > DENSE_MAX_AGENTS) and by full dense eigen-decompositions.
    let (p, edges, leaders) = generated();
    let soft = p.clone();
    let w = clique_weights(
        &p,
        &edges,
        |_, a| {
            if soft[(a[0], 0)] < 0.0 {
                1e-5
            } else {
                1.0
            }
        },
    );
    let d = check_stress_weights(&w, &p, &edges, &leaders).expect("valid at cond ~1e5");
    assert!(!d.spectrum_complete, "the sparse check ran");
    let omega = d.omega();
    let dense = sdp::sym_eigenvalues(&omega).unwrap();
    let followers: Vec<usize> = (0..300).filter(|i| !leaders.contains(i)).collect();
    let f = &followers;
    let ff = DMatrix::from_fn(f.len(), f.len(), |a, b| omega[(f[a], f[b])]);
    let dense_ff = sdp::sym_eigenvalues(&ff).unwrap();
    let (min_ff, max_ff) = (dense_ff[0], dense_ff[dense_ff.len() - 1]);
    assert!(max_ff / min_ff > 1e4, "cond {}", max_ff / min_ff);
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    assert!(
        rel(d.omega_ff_min().unwrap(), min_ff) < 1e-8,
        "{:?} vs {min_ff}",
        d.omega_ff_min()
    );
    assert!(
        rel(d.omega_ff_max().unwrap(), max_ff) < 1e-8,
        "{:?} vs {max_ff}",
        d.omega_ff_max()
    );
    // Rank n − d − 1 by the dense tolerance, and the smallest nontrivial eigenvalue of Ω.
    let tol = CHECK_TOL * dense[dense.len() - 1];
    assert_eq!(dense.iter().filter(|&&v| v > tol).count(), 297);
    assert_eq!(d.rank, 297);
    assert!(
        rel(d.eigenvalues[3], dense[3]) < 1e-6,
        "{} vs {}",
        d.eigenvalues[3],
        dense[3]
    );
    assert!(
        d.eigenvalues[..3].iter().all(|v| v.abs() <= tol),
        "{:?}",
        &d.eigenvalues[..3]
    );
}
