//! Tests of the stress design against the paper's Case 1 (eq. (70)) and Case 2, its
//! determinism and invariance, and generated formations; the failures it must report
//! are in `tests/rejections.rs`.

use super::*;
use std::time::Instant;

/// 1-based pairs as printed in the paper → 0-based.
fn zero_based(pairs: &[(usize, usize)]) -> Vec<(usize, usize)> {
    pairs.iter().map(|&(i, j)| (i - 1, j - 1)).collect()
}

fn pbar(positions: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, dp) = positions.shape();
    let mut pbar = DMatrix::from_element(n, dp + 1, 1.0);
    pbar.view_mut((0, 0), (n, dp)).copy_from(positions);
    pbar
}

/// Every property a valid design must have, checked independently of `evaluate`.
fn assert_valid(
    d: &StressDesign,
    positions: &DMatrix<f64>,
    edges: &[(usize, usize)],
    leaders: &[usize],
) {
    let (n, dp) = positions.shape();
    let omega = &d.omega();
    assert!((omega - omega.transpose()).amax() == 0.0, "Ω not symmetric");
    let residual = (omega * pbar(positions)).amax();
    assert!(residual < 1e-9, "‖Ω·P̄‖ = {residual:e}");
    let wnorm: f64 = d.weights.iter().map(|w| w * w).sum::<f64>().sqrt();
    assert!((wnorm - 1.0).abs() < 1e-12, "‖w‖ = {wnorm}");
    for (e, &(i, j)) in edges.iter().enumerate() {
        assert_eq!(omega[(i, j)], -d.weights[e]);
    }
    let lmax = d.eigenvalues[n - 1];
    assert!(d.eigenvalues[0] > -1e-9 * lmax);
    assert_eq!(d.rank, n - dp - 1);
    assert!(d.eigenvalues[dp] < 1e-9 * lmax && d.eigenvalues[dp + 1] > 1e-9 * lmax);
    assert_eq!(d.omega_ff_eigenvalues.len(), n - leaders.len());
    assert!(d.omega_ff_eigenvalues[0] > 0.0);
    let again =
        check_stress(omega, positions, edges, leaders).expect("designed Ω passes check_stress");
    assert_eq!(again.rank, d.rank);
}

// ---------------------------------------------------------------- Case 1 (Sec. IV)

fn case1() -> (DMatrix<f64>, Vec<(usize, usize)>, Vec<usize>) {
    #[rustfmt::skip]
    let p = DMatrix::from_row_slice(10, 3, &[
        2.0, 4.0, 0.0,   -2.0, -4.0, 0.0,   -2.0, 2.0, 4.0,   2.0, -2.0, 4.0,
        -2.0, 4.0, 0.0,  -4.0, 0.0, 0.0,    4.0, 0.0, 0.0,    2.0, -4.0, 0.0,
        2.0, 2.0, 4.0,   -2.0, -2.0, 4.0,
    ]);
    // Nonzero pattern of eq. (70), 1-based.
    let edges = zero_based(&[
        (1, 3),
        (1, 5),
        (1, 6),
        (1, 7),
        (1, 9),
        (1, 10),
        (2, 6),
        (2, 8),
        (2, 9),
        (2, 10),
        (3, 5),
        (3, 7),
        (3, 9),
        (3, 10),
        (4, 6),
        (4, 8),
        (4, 9),
        (4, 10),
        (5, 6),
        (5, 8),
        (5, 10),
        (6, 9),
        (6, 10),
        (7, 8),
        (7, 9),
        (8, 10),
        (9, 10),
    ]);
    (p, edges, vec![0, 1, 2, 3])
}

#[rustfmt::skip]
const EQ70: [f64; 100] = [
    0.41, 0.0, -0.05, 0.0, -0.27, 0.05, -0.10, 0.0, -0.09, 0.15,
    0.0, 0.56, 0.0, 0.0, 0.0, -0.23, 0.0, -0.34, 0.23, -0.23,
    -0.05, 0.0, 0.44, 0.0, -0.15, 0.0, 0.20, 0.0, -0.24, -0.20,
    0.0, 0.0, 0.0, 0.36, 0.0, 0.14, 0.0, -0.14, -0.14, -0.21,
    -0.27, 0.0, -0.15, 0.0, 0.51, -0.34, 0.0, 0.10, 0.0, 0.15,
    0.05, -0.23, 0.0, 0.14, -0.34, 0.52, 0.0, 0.0, 0.06, -0.21,
    -0.20, 0.0, 0.20, 0.0, 0.0, 0.0, 0.39, -0.20, -0.20, 0.0,
    0.0, -0.34, 0.0, -0.14, 0.10, 0.0, -0.20, 0.44, 0.0, 0.14,
    -0.09, 0.23, -0.24, -0.14, 0.0, 0.06, -0.20, 0.0, 0.56, -0.18,
    0.15, -0.23, -0.20, -0.21, 0.15, -0.21, 0.0, 0.14, -0.18, 0.59,
];

#[test]
fn case1_reproduces_eq70() {
    let (p, edges, leaders) = case1();
    let d = design_stress(&p, &edges, &leaders).expect("Case 1 design");
    assert_valid(&d, &p, &edges, &leaders);
    assert_eq!(d.rank, 6);
    let printed = DMatrix::from_row_slice(10, 10, &EQ70);
    eprintln!("Case 1 Ω (3 decimals):");
    for i in 0..10 {
        let row: Vec<String> = (0..10)
            .map(|j| format!("{:6.3}", d.omega()[(i, j)]))
            .collect();
        eprintln!("  [{}]", row.join(","));
    }
    let sums: Vec<String> = (0..10)
        .map(|i| format!("{:.2}", printed.row(i).sum()))
        .collect();
    eprintln!("row sums of the printed (70): [{}]", sums.join(", "));

    // The printed (1,7) = −0.10 is a typo: with it row 1 of (70) sums to 0.10, with the
    // (7,1) value −0.20 it sums to 0. Compare with both, assert against (7,1).
    let w17 = d.omega()[(0, 6)];
    eprintln!(
        "Ω[1][7] = Ω[7][1] = {w17:.4}: |Δ| to printed (1,7) = −0.10 is {:.4}, to (7,1) = −0.20 is {:.4}",
        (w17 + 0.10).abs(),
        (w17 + 0.20).abs()
    );
    assert!((w17 + 0.20).abs() <= 0.025, "Ω[0][6] = {w17}");

    // All other entries. The printed Ω_44 = 0.36 contradicts its own row: the printed
    // off-diagonal entries of row 4 force Ω_44 = 0.35 for a zero row sum (Ω·1 = 0).
    let mut max_dev: f64 = 0.0;
    let mut worst = (0, 0);
    for i in 0..10 {
        for j in 0..10 {
            if (i, j) == (0, 6) || (i, j) == (6, 0) || (i, j) == (3, 3) {
                continue;
            }
            let dev = (d.omega()[(i, j)] - printed[(i, j)]).abs();
            if dev > max_dev {
                max_dev = dev;
                worst = (i, j);
            }
        }
    }
    let w44 = d.omega()[(3, 3)];
    let implied44 = -(printed.row(3).sum() - printed[(3, 3)]);
    eprintln!(
        "max |Ω − (70)| over the other 97 entries = {max_dev:.4} at 1-based ({}, {}); Ω_44 = {w44:.4} vs printed 0.36 (|Δ| {:.4}) and row-implied {implied44:.2} (|Δ| {:.4})",
        worst.0 + 1,
        worst.1 + 1,
        (w44 - 0.36).abs(),
        (w44 - implied44).abs()
    );
    assert!(max_dev <= 0.025, "max deviation {max_dev} at {worst:?}");
    assert!(
        (w44 - implied44).abs() <= 0.025 && (w44 - 0.36).abs() <= 0.03,
        "Ω_44 = {w44}"
    );
    eprintln!(
        "Case 1 eigenvalues {:?}\n  λ(Ω_ff) {:?}",
        d.eigenvalues, d.omega_ff_eigenvalues
    );
}

#[test]
fn case1_printed_eq70_fails_check() {
    let (p, edges, leaders) = case1();
    let printed = DMatrix::from_row_slice(10, 10, &EQ70);
    eprintln!(
        "printed (70): max |Ω·P̄| = {:.3}",
        (&printed * pbar(&p)).amax()
    );
    let err = check_stress(&printed, &p, &edges, &leaders).unwrap_err();
    assert!(
        matches!(err, StressError::NotSymmetric { i: 0, j: 6, .. }),
        "{err}"
    );
    // Symmetrized, the rounding still breaks Ω·[P 1] = 0.
    let sym = (&printed + printed.transpose()) * 0.5;
    let err = check_stress(&sym, &p, &edges, &leaders).unwrap_err();
    assert!(matches!(err, StressError::NotEquilibrium { .. }), "{err}");
    let raw = (&sym * pbar(&p)).amax();
    eprintln!("printed (70), symmetrized: max |Ω·P̄| = {raw:.3}; {err}");
    assert!(raw > 0.01);
}

// ---------------------------------------------------------------- Case 2 (Sec. IV)

fn case2() -> (DMatrix<f64>, Vec<(usize, usize)>, Vec<usize>) {
    // Position components (x, y) = state components 0 and 2 of P(a).
    #[rustfmt::skip]
    let p = DMatrix::from_row_slice(7, 2, &[
        -1.0, 1.0,  -1.0, -1.0,  0.0, -1.0,  1.0, -1.0,  1.0, 0.0,  1.0, 1.0,  0.0, 1.0,
    ]);
    let edges = zero_based(&[
        (1, 2),
        (1, 4),
        (1, 7),
        (2, 3),
        (2, 6),
        (3, 4),
        (4, 5),
        (5, 6),
        (6, 7),
    ]);
    (p, edges, vec![0, 1, 2])
}

#[test]
fn case2_unique_stress() {
    let (p, edges, leaders) = case2();
    let d = design_stress(&p, &edges, &leaders).expect("Case 2 design");
    assert_valid(&d, &p, &edges, &leaders);
    assert_eq!(d.rank, 4);
    let s = 27f64.sqrt();
    let expected = [1.0, -1.0, 2.0, 2.0, -1.0, 2.0, 2.0, 2.0, 2.0].map(|v| v / s);
    for (e, (&w, &x)) in d.weights.iter().zip(&expected).enumerate() {
        assert!((w - x).abs() < 1e-9, "w[{e}] = {w}, expected {x}");
    }
    let positive = &d.eigenvalues[3..];
    for (&l, &x) in positive.iter().zip(&[0.77, 0.88, 1.15, 1.43]) {
        assert!((l - x).abs() <= 0.005, "λ(Ω) = {positive:?}");
    }
    for (&l, &x) in d
        .omega_ff_eigenvalues
        .iter()
        .zip(&[0.043, 0.417, 0.930, 1.304])
    {
        assert!(
            (l - x).abs() <= 0.0005,
            "λ(Ω_ff) = {:?}",
            d.omega_ff_eigenvalues
        );
    }
    eprintln!(
        "Case 2: λ(Ω) = {:?}\n  λ(Ω_ff) = {:?}",
        d.eigenvalues, d.omega_ff_eigenvalues
    );
}

#[test]
fn deterministic_bits() {
    let (p, edges, leaders) = case1();
    let a = design_stress(&p, &edges, &leaders).unwrap();
    let b = design_stress(&p, &edges, &leaders).unwrap();
    assert_eq!(a.omega(), b.omega());
    assert_eq!(a.weights, b.weights);
    // Edge order and orientation do not matter beyond the order of `weights`.
    let swapped: Vec<(usize, usize)> = edges.iter().rev().map(|&(i, j)| (j, i)).collect();
    let c = design_stress(&p, &swapped, &leaders).unwrap();
    assert!((&a.omega() - &c.omega()).amax() < 1e-9);
}

#[test]
fn affine_invariance() {
    // Equilibrium stresses and range([P 1]) are invariant under p ↦ A p + b (A
    // invertible), so the designed Ω must be too (Zhao 2018, Lemma on affine invariance).
    let (p, edges, leaders) = case1();
    let a = DMatrix::from_row_slice(3, 3, &[2.0, 1.0, 0.0, 0.0, 0.5, -1.0, 1.0, 0.0, 3.0]);
    let moved = (&p * a.transpose()).map(|v| 1e4 * v + 123.0);
    let d0 = design_stress(&p, &edges, &leaders).unwrap();
    let d1 = design_stress(&moved, &edges, &leaders).unwrap();
    let dev = (&d0.omega() - &d1.omega()).amax();
    assert!(dev < 1e-8, "Ω changed by {dev:e} under an affine map");
}

// ---------------------------------------------------------------- failures

#[test]
fn all_leaders_simplex() {
    // n = dp + 1: every agent is a leader and Ω = 0 is the only (and a valid) stress.
    let p = DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
    let d = design_stress(&p, &[(0, 1), (1, 2), (0, 2)], &[0, 1, 2]).unwrap();
    assert_eq!(d.rank, 0);
    assert!(d.omega().iter().all(|&v| v == 0.0));
    assert!(d.omega_ff_eigenvalues.is_empty());
}

// ---------------------------------------------------------------- generic formations

fn check_generic(n: usize, dp: usize, seed: u64) -> std::time::Duration {
    let (p, edges) = stacked_formation(n, dp, seed);
    assert_eq!(p.shape(), (n, dp));
    assert_eq!(edges.len(), dp * (dp + 1) / 2 + (n - dp - 1) * (dp + 1));
    let leaders: Vec<usize> = (0..=dp).collect();
    let start = Instant::now();
    let d =
        design_stress(&p, &edges, &leaders).unwrap_or_else(|e| panic!("n = {n}, dp = {dp}: {e}"));
    let elapsed = start.elapsed();
    assert_valid(&d, &p, &edges, &leaders);
    eprintln!(
        "generic n = {n}, dp = {dp}, |E| = {}: λ_min+(Ω) = {:.3e}, λ_min(Ω_ff) = {:.3e}, design {elapsed:.3?}",
        edges.len(),
        d.eigenvalues[dp + 1],
        d.omega_ff_eigenvalues[0]
    );
    elapsed
}

#[test]
fn stacked_formations_admit_stress() {
    for dp in [2, 3] {
        for n in [10, 30] {
            check_generic(n, dp, 7);
        }
    }
    let (a, ea) = stacked_formation(30, 2, 1);
    let (b, eb) = stacked_formation(30, 2, 1);
    assert_eq!((a.clone(), ea.clone()), (b, eb));
    assert_ne!(a, stacked_formation(30, 2, 2).0);
    assert_eq!(stacked_formation(2, 2, 0).1, vec![(0, 1)]);
    assert_eq!(stacked_formation(4, 0, 0).0.shape(), (4, 0));
}

#[test]
fn hundred_agents() {
    for dp in [2, 3] {
        let elapsed = check_generic(100, dp, 2024);
        eprintln!("100 agents, dp = {dp}: design_stress took {elapsed:.3?}");
    }
}

mod rejections;
