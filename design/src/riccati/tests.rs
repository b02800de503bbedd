//! Tests of the Riccati design: the paper's Case 1 and Case 2 gains, known CAREs,
//! and every rejection (shapes, non-finite, not stabilizable, not detectable).

use super::*;

fn m(rows: usize, cols: usize, v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(rows, cols, v)
}
fn case1() -> (DMatrix<f64>, DMatrix<f64>) {
    let a = m(3, 3, &[1., 1., 0., -1., 0., 0., 1., 0., 1.]);
    let b = m(3, 3, &[0., 1., 0., -1., 0., 0., -1., 1., 1.]);
    (a, b)
}
fn case2() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let a = DMatrix::<f64>::identity(2, 2).kronecker(&m(2, 2, &[0., 1., 0., 0.]));
    let b = m(4, 2, &[0., 0., 1., 0., 0., 0., 0., 1.]);
    let c = m(2, 4, &[1., 1., 0., 0., 0., 0., 1., 1.]);
    (a, b, c)
}
fn max_re(m: &DMatrix<f64>) -> f64 {
    max_real_part(m).unwrap()
}
/// ‖PA + AᵀP − PBBᵀP + R‖_F, written out independently of the solver.
fn care_res(a: &DMatrix<f64>, b: &DMatrix<f64>, r: &DMatrix<f64>, p: &DMatrix<f64>) -> f64 {
    (p * a + a.transpose() * p - p * b * b.transpose() * p + r).norm()
}

#[test]
fn paper_case1_matches_printed_p_and_k() {
    let (a, b) = case1();
    let r1 = DMatrix::identity(3, 3);
    let (p, k) = state_feedback(&a, &b, &r1).unwrap();
    println!("Case 1 P = {p:.17}K = {k:.17}");
    // As printed in the paper; P12 = 0.57 is the misprint (true P12 = P21 ≈ 0.5566).
    let p_paper = [2.20, 0.57, -0.35, 0.56, 1.98, -0.94, -0.35, -0.94, 1.52];
    let k_paper = [0.21, 1.04, 0.58, -1.85, 0.39, -1.18, 0.35, 0.94, -1.52];
    for (idx, (pp, kp)) in p_paper.iter().zip(k_paper).enumerate() {
        let (i, j) = (idx / 3, idx % 3);
        assert!((p[(i, j)] - pp).abs() < 0.015, "P[{i},{j}] = {}", p[(i, j)]);
        assert!((k[(i, j)] - kp).abs() < 0.015, "K[{i},{j}] = {}", k[(i, j)]);
    }
    assert!(care_res(&a, &b, &r1, &p) < 1e-9);
    assert_eq!(p, p.transpose());
    assert!((&k + b.transpose() * &p).norm() < 1e-14);
    assert!(max_re(&(&a + &b * &k)) < 0.0);
}

#[test]
fn paper_case2_closed_forms() {
    // Per (x, v) block with R = I: PA + AᵀP − PbbᵀP + I = 0 gives p12² = 1,
    // p11 = p12·p22, 2·p12 − p22² + 1 = 0 ⇒ P = [√3, 1; 1, √3], K = −[1, √3].
    // Dual with c = [1, 1]: (q12 + q22)² = 1, q22 = (q11 + q12)(q12 + q22),
    // 2·q12 − (q11 + q12)² + 1 = 0 ⇒ Q = I (stabilizing root), F = −[1; 1].
    let (a, b, c) = case2();
    let id = DMatrix::identity(4, 4);
    let (p, k) = state_feedback(&a, &b, &id).unwrap();
    let (q, f) = observer_gain(&a, &c, &id).unwrap();
    println!("Case 2 P = {p:.17}K = {k:.17}Q = {q:.17}F = {f:.17}");
    let s3 = 3f64.sqrt();
    let i2 = DMatrix::<f64>::identity(2, 2);
    let p_exp = i2.kronecker(&m(2, 2, &[s3, 1., 1., s3]));
    let k_exp = i2.kronecker(&m(1, 2, &[-1., -s3]));
    assert!((&p - p_exp).norm() < 1e-12 && (&k - k_exp).norm() < 1e-12);
    assert!((&q - &id).norm() < 1e-12 && (&f + c.transpose()).norm() < 1e-12);
    // Dual: QAᵀ + AQ − QCᵀCQ + R₂ is the CARE residual of (Aᵀ, Cᵀ).
    assert!(care_res(&a, &b, &id, &p) < 1e-9);
    assert!(care_res(&a.transpose(), &c.transpose(), &id, &q) < 1e-9);
    assert!(max_re(&(&a + &b * &k)) < 0.0 && max_re(&(&a + &f * &c)) < 0.0);
}

#[test]
fn scalar_case_is_one_plus_sqrt2() {
    let one = DMatrix::from_element(1, 1, 1.0);
    let (p, k) = state_feedback(&one, &one, &one).unwrap();
    assert!((p[(0, 0)] - (1.0 + 2f64.sqrt())).abs() < 1e-13);
    assert!((k[(0, 0)] + 1.0 + 2f64.sqrt()).abs() < 1e-13);
    // Single integrators A = 0, B = I: P = I, K = −I (also A = 0 in the PBH test).
    let (a, id) = (DMatrix::zeros(3, 3), DMatrix::identity(3, 3));
    let (p, k) = state_feedback(&a, &id, &id).unwrap();
    assert!((&p - &id).norm() < 1e-12 && (&k + &id).norm() < 1e-12);
    let e = check_stabilizable(&a, &DMatrix::zeros(3, 1)).unwrap_err();
    assert_eq!(
        e,
        RiccatiError::NotStabilizable {
            eigenvalue: "0+0i".into()
        }
    );
}

#[test]
fn stabilizable_but_uncontrollable_and_larger_systems_solve() {
    // Mode −2 is uncontrollable but stable: PBH must only look at Re λ ≥ 0.
    let a = m(2, 2, &[1., 0., 0., -2.]);
    let (p, _) = state_feedback(&a, &m(2, 1, &[1., 0.]), &DMatrix::identity(2, 2)).unwrap();
    assert!((p[(1, 1)] - 0.25).abs() < 1e-12 && (p[(0, 0)] - (1.0 + 2f64.sqrt())).abs() < 1e-12);
    // Deterministic pseudo-random 7×7 system with 2 inputs.
    let mut s = 12345u64;
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
    };
    let a = DMatrix::from_fn(7, 7, |_, _| rnd());
    let b = DMatrix::from_fn(7, 2, |_, _| rnd());
    let r = DMatrix::identity(7, 7) * 2.0;
    let (p, k) = state_feedback(&a, &b, &r).unwrap();
    assert!(care_res(&a, &b, &r, &p) < 1e-9 * p.norm().max(1.0));
    assert!(max_re(&(&a + &b * &k)) < 0.0);
}

#[test]
fn pbh_failures_name_the_mode() {
    let a = m(2, 2, &[1., 0., 0., 2.]);
    let e = state_feedback(&a, &m(2, 1, &[1., 0.]), &DMatrix::identity(2, 2)).unwrap_err();
    let two = "2+0i".to_string();
    assert_eq!(
        e,
        RiccatiError::NotStabilizable {
            eigenvalue: two.clone()
        },
        "{e}"
    );
    assert_eq!(
        e.to_string(),
        "(A, B) is not stabilizable: the mode λ = 2+0i of A is not controllable"
    );
    // Relative tolerance: scaling (A, B) must not change the verdict.
    for s in [1e-6, 1e6] {
        assert!(check_stabilizable(&(&a * s), &(m(2, 1, &[1., 0.]) * s)).is_err());
        let (a1, b1) = case1();
        assert_eq!(check_stabilizable(&(a1 * s), &(b1 * s)), Ok(()));
    }
    let e = observer_gain(&a, &m(1, 2, &[1., 0.]), &DMatrix::identity(2, 2)).unwrap_err();
    assert_eq!(e, RiccatiError::NotDetectable { eigenvalue: two });
    // Unstable complex pair 0.5 ± i not reached by the input; also a marginal λ = 0.
    let a = m(3, 3, &[0.5, 1., 0., -1., 0.5, 0., 0., 0., -1.]);
    let e = check_stabilizable(&a, &m(3, 1, &[0., 0., 1.])).unwrap_err();
    assert!(
        matches!(&e, RiccatiError::NotStabilizable { eigenvalue }
        if eigenvalue == "0.5+1i" || eigenvalue == "0.5-1i"),
        "{e}"
    );
    let zero = DMatrix::zeros(1, 1);
    assert!(matches!(
        check_detectable(&zero, &zero),
        Err(RiccatiError::NotDetectable { .. })
    ));
}

#[test]
fn bad_inputs_give_typed_errors() {
    let (a, b) = case1();
    let id = DMatrix::identity(3, 3);
    let e = state_feedback(&a, &DMatrix::zeros(2, 3), &id).unwrap_err();
    assert!(matches!(e, RiccatiError::ShapeMismatch { what: "B", .. }));
    let msg = "shape mismatch: B has shape 2×3, expected 3 rows and ≥ 1 column (A is 3×3)";
    assert_eq!(e.to_string(), msg);
    let e = state_feedback(&DMatrix::zeros(2, 3), &b, &id).unwrap_err();
    assert!(matches!(e, RiccatiError::ShapeMismatch { what: "A", .. }));
    let e = state_feedback(&a, &b, &DMatrix::identity(2, 2)).unwrap_err();
    assert!(matches!(e, RiccatiError::ShapeMismatch { what: "R1", .. }));
    let e = observer_gain(&a, &DMatrix::zeros(1, 2), &id).unwrap_err();
    assert!(matches!(e, RiccatiError::ShapeMismatch { what: "C", .. }));
    let not_pd = [
        -&id,
        m(3, 3, &[1., 0.5, 0., 0., 1., 0., 0., 0., 1.]),
        DMatrix::zeros(3, 3),
    ];
    for r in &not_pd {
        let e = state_feedback(&a, &b, r).unwrap_err();
        assert_eq!(e, RiccatiError::NotSymmetricPositiveDefinite { name: "R1" });
        assert_eq!(e.to_string(), "R1 must be symmetric positive definite");
        let e = observer_gain(&a, &b, r).unwrap_err();
        assert_eq!(e, RiccatiError::NotSymmetricPositiveDefinite { name: "R2" });
    }
    let mut nan = a.clone();
    nan[(1, 2)] = f64::NAN;
    let got = [
        (state_feedback(&nan, &b, &id).err(), "A"),
        (check_detectable(&a, &(&b * f64::INFINITY)).err(), "C"),
        (observer_gain(&a, &b, &(&id * f64::NAN)).err(), "R2"),
    ];
    for (e, what) in got {
        assert_eq!(e, Some(RiccatiError::NonFinite { what }));
    }
    assert_eq!(
        fmt_complex(Complex::new(0.5, -0.8660254037844386)),
        "0.5-0.866025i"
    );
    assert_eq!(fmt_complex(Complex::new(-0.0, -1e-12)), "0+0i");
}
