//! Remark 3: the leaders' compensation term vᵢ with (A + BK)p*ᵢ + Bvᵢ = 0.
//!
//! A leader is driven to its target p*ᵢ by uᵢ = K p̂ᵢ + vᵢ (Theorem 1), which makes p*ᵢ an
//! equilibrium only if (A + BK)p*ᵢ + Bvᵢ = 0 is solvable. Remark 3 distinguishes two cases:
//! (1) B of full row rank: every target works and vᵢ = −B⁺(A + BK)p*ᵢ with B⁺ = Bᵀ(BBᵀ)⁻¹;
//! (2) B of full column rank: with U = [U₁; U₂] invertible, U₁B = I_m, U₂B = 0, the target
//! must satisfy U₂Ap*ᵢ = 0 and then vᵢ = −U₁(A + BK)p*ᵢ. [`Compensation`] precomputes the
//! matrices once per design and checks each target; failures are typed errors, never panics.

use nalgebra::linalg::{Cholesky, SVD};
use nalgebra::{DMatrix, DVector};

/// Relative tolerance of the reachability test ‖U₂Ap*‖ ≤ tol·max(1, ‖A‖‖p*‖).
const REACH_TOL: f64 = 1e-9;

/// Why the compensation could not be set up or computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompensationError {
    /// A matrix or vector has the wrong shape.
    #[error("shape mismatch: {what} has {found}, expected {expected}")]
    ShapeMismatch {
        what: &'static str,
        expected: String,
        found: String,
    },
    /// An input holds NaN or ±∞.
    #[error("{what} contains a non-finite entry (NaN or ±∞)")]
    NonFinite { what: &'static str },
    /// B is neither of full row rank nor of full column rank (Remark 3 needs one of them).
    #[error("B ({rows}×{cols}) has rank {rank}: it must have full row rank or full column rank")]
    RankDeficient {
        rank: usize,
        rows: usize,
        cols: usize,
    },
    /// Full-column-rank case: Ap* ∉ range(B), so no constant vᵢ makes p* an equilibrium.
    #[error("target is not reachable with a constant compensation: U2·A·p* ≠ 0 (‖U2·A·p*‖ = {residual:.3e} > tolerance {tolerance:.3e})")]
    TargetNotReachable { residual: f64, tolerance: f64 },
    /// A numerical step failed (SVD without convergence, inaccurate U₂).
    #[error("numerical failure: {detail}")]
    Numerical { detail: &'static str },
}

/// Which case of Remark 3 applies (B square and invertible counts as `FullRowRank`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum CompensationForm {
    /// Remark 3 (1): rank B = d ≤ m; every target is reachable.
    FullRowRank,
    /// Remark 3 (2): rank B = m < d; targets must satisfy U₂Ap* = 0.
    FullColumnRank,
}

/// Precomputed solver for vᵢ given p*ᵢ.
#[derive(Debug, Clone)]
pub struct Compensation {
    form: CompensationForm,
    /// A + BK (d×d).
    a_bk: DMatrix<f64>,
    /// B⁺ (m×d): Bᵀ(BBᵀ)⁻¹ for full row rank, U₁ = (BᵀB)⁻¹Bᵀ for full column rank.
    b_pinv: DMatrix<f64>,
    /// U₁ and U₂ of Remark 3 (2); `None` for full row rank.
    u: Option<(DMatrix<f64>, DMatrix<f64>)>,
    /// U₂A ((d−m)×d), empty for full row rank.
    u2_a: DMatrix<f64>,
    /// ‖A‖_F, scale of the reachability tolerance.
    a_norm: f64,
}

impl Compensation {
    /// Precompute from A (d×d), B (d×m, rank m), K (m×d).
    pub fn new(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        k: &DMatrix<f64>,
    ) -> Result<Self, CompensationError> {
        let d = a.nrows();
        let m = b.ncols();
        shape(
            "A",
            a,
            d.max(1),
            d.max(1),
            "a non-empty square matrix".into(),
        )?;
        shape(
            "B",
            b,
            d,
            m.max(1),
            format!("{d} rows and ≥ 1 column (A is {d}×{d})"),
        )?;
        shape(
            "K",
            k,
            m,
            d,
            format!("shape {m}×{d} (B is {d}×{m}, A is {d}×{d})"),
        )?;

        let sv = singular_values(b.clone())?;
        let s_max = sv.iter().copied().fold(0.0, f64::max);
        let tol = d.max(m) as f64 * f64::EPSILON * s_max;
        let rank = sv.iter().filter(|&&s| s > tol).count();
        let form = if rank == d {
            CompensationForm::FullRowRank
        } else if rank == m {
            CompensationForm::FullColumnRank
        } else {
            return Err(CompensationError::RankDeficient {
                rank,
                rows: d,
                cols: m,
            });
        };
        // B⁺ = Bᵀ(BBᵀ)⁻¹ (full row rank) resp. U₁ = (BᵀB)⁻¹Bᵀ (full column rank).
        let b_pinv = match form {
            CompensationForm::FullRowRank => left_inverse(&b.transpose()).map(|x| x.transpose()),
            CompensationForm::FullColumnRank => left_inverse(b),
        }
        .ok_or(CompensationError::RankDeficient {
            rank,
            rows: d,
            cols: m,
        })?;

        let (u, u2_a) = match form {
            CompensationForm::FullRowRank => (None, DMatrix::zeros(0, d)),
            CompensationForm::FullColumnRank => {
                let u2 = left_null_basis(b, &b_pinv)?;
                let u2_a = &u2 * a;
                (Some((b_pinv.clone(), u2)), u2_a)
            }
        };
        Ok(Self {
            form,
            a_bk: a + b * k,
            b_pinv,
            u,
            u2_a,
            a_norm: a.norm(),
        })
    }

    /// Which case of Remark 3 applies.
    pub fn form(&self) -> CompensationForm {
        self.form
    }

    /// For FullColumnRank: U1 (m×d) with U1·B = I. None for FullRowRank.
    pub fn u1(&self) -> Option<&DMatrix<f64>> {
        self.u.as_ref().map(|(u1, _)| u1)
    }

    /// For FullColumnRank: U2 ((d−m)×d) with U2·B = 0 and orthonormal rows, so that
    /// U = [U1; U2] is invertible. None for FullRowRank.
    pub fn u2(&self) -> Option<&DMatrix<f64>> {
        self.u.as_ref().map(|(_, u2)| u2)
    }

    /// vᵢ for the target p*ᵢ (length d). FullRowRank: v = −B⁺(A+BK)p* with
    /// B⁺ = Bᵀ(BBᵀ)⁻¹. FullColumnRank: requires U2·A·p* = 0 (relative tolerance
    /// 1e-9·max(1, ‖A‖‖p*‖)), else `TargetNotReachable`; then v = −U1(A+BK)p*.
    pub fn v_for(&self, target: &DVector<f64>) -> Result<DVector<f64>, CompensationError> {
        let d = self.a_bk.nrows();
        if target.len() != d {
            return Err(CompensationError::ShapeMismatch {
                what: "the target p*",
                expected: format!("length {d} (A is {d}×{d})"),
                found: format!("length {}", target.len()),
            });
        }
        if !target.iter().all(|x| x.is_finite()) {
            return Err(CompensationError::NonFinite {
                what: "the target p*",
            });
        }
        if self.form == CompensationForm::FullColumnRank {
            // Remark 3 (2): U₂Ap* = 0, i.e. Ap* ∈ range(B); ‖U₂Ap*‖ is its distance.
            let residual = (&self.u2_a * target).norm();
            let tolerance = REACH_TOL * (self.a_norm * target.norm()).max(1.0);
            if residual.is_nan() || residual > tolerance {
                return Err(CompensationError::TargetNotReachable {
                    residual,
                    tolerance,
                });
            }
        }
        // (A + BK)p* + Bv = 0  ⇒  v = −B⁺(A + BK)p* (B⁺ = U₁ in the column-rank case).
        Ok(-(&self.b_pinv * (&self.a_bk * target)))
    }
}

fn shape(
    what: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
    expected: String,
) -> Result<(), CompensationError> {
    if m.shape() != (rows, cols) {
        return Err(CompensationError::ShapeMismatch {
            what,
            expected,
            found: format!("shape {}×{}", m.nrows(), m.ncols()),
        });
    }
    if !m.iter().all(|x| x.is_finite()) {
        return Err(CompensationError::NonFinite { what });
    }
    Ok(())
}

/// (MᵀM)⁻¹Mᵀ for a full-column-rank `m`. The literal normal-equation formula (Cholesky)
/// is exact on simple B such as the paper's; if it is not accurate to 1e-12 in
/// ‖XM − I‖ (ill-conditioned M), fall back to the stable thin QR: X = R⁻¹Qᵀ.
fn left_inverse(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let id = DMatrix::identity(m.ncols(), m.ncols());
    let accurate = |x: &DMatrix<f64>| (x * m - &id).norm() <= 1e-12;
    if let Some(chol) = Cholesky::new(m.transpose() * m) {
        let x = chol.solve(&m.transpose());
        if accurate(&x) {
            return Some(x);
        }
    }
    let qr = m.clone().qr();
    let x = qr.r().solve_upper_triangular(&qr.q().transpose())?;
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// U₂ ((d−m)×d): orthonormal rows spanning the left null space of B, so U₂B = 0 and
/// U = [U₁; U₂] is invertible (U₂ ⟂ range B). Pivoted Gram–Schmidt on the columns of the
/// projector I − B·U₁ gives a canonical basis (exactly the paper's rows [1,0,0,0],
/// [0,0,1,0] in Case 2). For ill-conditioned B that projector is inaccurate, so the
/// result is verified (‖U₂B‖ ≤ 1e-12·‖B‖, U₂U₂ᵀ = I) and otherwise redone with the
/// projector I − QQᵀ from the Householder QR of B, which is accurate for any rank-m B.
fn left_null_basis(b: &DMatrix<f64>, u1: &DMatrix<f64>) -> Result<DMatrix<f64>, CompensationError> {
    let (d, m) = b.shape();
    let id = DMatrix::identity(d, d);
    let accurate = |u2: &DMatrix<f64>| {
        (u2 * b).norm() <= 1e-12 * b.norm()
            && (u2 * u2.transpose() - DMatrix::identity(d - m, d - m)).norm() <= 1e-12
    };
    let u2 = rows_spanning(&id - b * u1, d - m);
    if accurate(&u2) {
        return Ok(u2);
    }
    let q = b.clone().qr().q();
    let u2 = rows_spanning(&id - &q * q.transpose(), d - m);
    accurate(&u2)
        .then_some(u2)
        .ok_or(CompensationError::Numerical {
            detail: "no accurate basis U2 of the left null space of B",
        })
}

/// `k` orthonormal rows spanning the range of the (symmetric) projector `proj` of rank k,
/// by Gram–Schmidt with column pivoting (largest remaining column first).
fn rows_spanning(mut proj: DMatrix<f64>, k: usize) -> DMatrix<f64> {
    let d = proj.nrows();
    let mut rows = DMatrix::zeros(k, d);
    for r in 0..k {
        // An exact projector of rank k − r has a column of norm ≥ √((k − r)/d).
        let (j, norm) = (0..d)
            .map(|j| (j, proj.column(j).norm()))
            .fold((0, 0.0), |best, c| if c.1 > best.1 { c } else { best });
        if norm < 0.5 / (d as f64).sqrt() {
            break; // leaves zero rows; the caller's verification rejects them
        }
        let mut q = proj.column(j) / norm;
        for _ in 0..2 {
            for i in 0..r {
                let prev = rows.row(i).transpose();
                q -= &prev * prev.dot(&q);
            }
        }
        q /= q.norm();
        proj -= &q * (q.transpose() * &proj);
        rows.row_mut(r).copy_from(&q.transpose());
    }
    rows
}

/// Singular values of `m` (unordered).
fn singular_values(m: DMatrix<f64>) -> Result<Vec<f64>, CompensationError> {
    let iters = 1000 * (m.nrows() + m.ncols());
    SVD::try_new_unordered(m, false, false, f64::EPSILON, iters)
        .map(|svd| svd.singular_values.iter().copied().collect())
        .ok_or(CompensationError::Numerical {
            detail: "the SVD of B did not converge",
        })
}

#[cfg(test)]
mod tests {
    use super::super::riccati::state_feedback;
    use super::*;

    fn m(rows: usize, cols: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(rows, cols, v)
    }
    fn eq_residual(a: &DMatrix<f64>, b: &DMatrix<f64>, k: &DMatrix<f64>, p: &[f64]) -> f64 {
        let comp = Compensation::new(a, b, k).unwrap();
        let p = DVector::from_column_slice(p);
        let v = comp.v_for(&p).unwrap();
        ((a + b * k) * &p + b * v).norm()
    }

    #[test]
    fn paper_case1_full_row_rank() {
        let a = m(3, 3, &[1., 1., 0., -1., 0., 0., 1., 0., 1.]);
        let b = m(3, 3, &[0., 1., 0., -1., 0., 0., -1., 1., 1.]);
        let (_, k) = state_feedback(&a, &b, &DMatrix::identity(3, 3)).unwrap();
        let comp = Compensation::new(&a, &b, &k).unwrap();
        assert_eq!(comp.form(), CompensationForm::FullRowRank);
        assert!(comp.u1().is_none() && comp.u2().is_none());
        // Paper: v = −B⁻¹(A + BK)p* for the invertible B of Case 1.
        let p = DVector::from_column_slice(&[2., 4., 0.]);
        let v = comp.v_for(&p).unwrap();
        let b_inv = b.clone().try_inverse().unwrap();
        assert!((&v + &b_inv * (&a + &b * &k) * &p).norm() < 1e-12);
        assert!(((&a + &b * &k) * &p + &b * &v).norm() < 1e-12);
        // All ten nominal positions of Case 1.
        let nominal = [
            [2., 4., 0.],
            [-2., -4., 0.],
            [-2., 2., 4.],
            [2., -2., 4.],
            [-2., 4., 0.],
            [-4., 0., 0.],
            [4., 0., 0.],
            [2., -4., 0.],
            [2., 2., 4.],
            [-2., -2., 4.],
        ];
        for p in nominal {
            assert!(eq_residual(&a, &b, &k, &p) < 1e-12);
        }
    }

    #[test]
    fn paper_case2_full_column_rank() {
        let a = DMatrix::<f64>::identity(2, 2).kronecker(&m(2, 2, &[0., 1., 0., 0.]));
        let b = m(4, 2, &[0., 0., 1., 0., 0., 0., 0., 1.]);
        let (_, k) = state_feedback(&a, &b, &DMatrix::identity(4, 4)).unwrap();
        let comp = Compensation::new(&a, &b, &k).unwrap();
        assert_eq!(comp.form(), CompensationForm::FullColumnRank);
        // U1 exactly as printed in the paper.
        let u1 = comp.u1().unwrap();
        assert_eq!(u1, &m(2, 4, &[0., 1., 0., 0., 0., 0., 0., 1.]), "{u1}");
        // U2 spans the rows [1,0,0,0], [0,0,1,0] (up to rotation): U2ᵀU2 = diag(1,0,1,0).
        let u2 = comp.u2().unwrap();
        assert_eq!(u2.shape(), (2, 4));
        assert_eq!(u2, &m(2, 4, &[1., 0., 0., 0., 0., 0., 1., 0.]), "{u2}");
        assert!((u2 * &b).norm() < 1e-15);
        assert!((u2 * u2.transpose() - DMatrix::identity(2, 2)).norm() < 1e-14);
        let proj = DMatrix::from_diagonal(&DVector::from_column_slice(&[1., 0., 1., 0.]));
        assert!((u2.transpose() * u2 - proj).norm() < 1e-14);
        let u = DMatrix::from_fn(4, 4, |i, j| if i < 2 { u1[(i, j)] } else { u2[(i - 2, j)] });
        assert!(u.determinant().abs() > 0.5);
        // Zero-velocity target: Ap* = 0, so v = −Kp* = [1, −1] (K block = −[1, √3]).
        let p = DVector::from_column_slice(&[1., 0., -1., 0.]);
        let v = comp.v_for(&p).unwrap();
        assert!(
            (&v - DVector::from_column_slice(&[1., -1.])).norm() < 1e-12,
            "{v}"
        );
        assert!(((&a + &b * &k) * &p + &b * &v).norm() < 1e-12);
        // Nonzero velocity: Ap* = [1, 0, 0, 0] ∉ range(B).
        let e = comp
            .v_for(&DVector::from_column_slice(&[1., 1., 0., 0.]))
            .unwrap_err();
        let CompensationError::TargetNotReachable { residual, .. } = e else {
            panic!("expected TargetNotReachable, got {e}");
        };
        assert!((residual - 1.0).abs() < 1e-12);
        assert!(e.to_string().contains("U2·A·p* ≠ 0") && e.to_string().contains("1.000e0"));
    }

    #[test]
    fn other_shapes_of_b() {
        // Wide B (redundant actuators, Remark 3 (1)) and a tall single-input chain.
        let a = m(2, 2, &[0., 1., -1., 0.5]);
        let b = m(2, 3, &[1., 0., 1., 0., 1., 1.]);
        let k = m(3, 2, &[-1., 0., 0., -1., 0.5, 0.5]);
        assert_eq!(
            Compensation::new(&a, &b, &k).unwrap().form(),
            CompensationForm::FullRowRank
        );
        assert!(eq_residual(&a, &b, &k, &[3., -7.]) < 1e-12);
        let a = m(3, 3, &[0., 1., 0., 0., 0., 1., 0., 0., 0.]);
        let b = m(3, 1, &[0., 0., 2.]);
        let k = m(1, 3, &[-1., -2., -3.]);
        let comp = Compensation::new(&a, &b, &k).unwrap();
        assert!((comp.u2().unwrap() * &b).norm() < 1e-15);
        assert!(eq_residual(&a, &b, &k, &[5., 0., 0.]) < 1e-12);
        assert!(comp
            .v_for(&DVector::from_column_slice(&[0., 0., 1.]))
            .is_err());
        // Ill-conditioned B: the normal equations (κ ≈ 2e7) resp. the projector I − B·U1
        // (κ ≈ 2e10) are too inaccurate, so the QR fallbacks must take over.
        for eps in [1e-7, 1e-10] {
            let b = m(4, 2, &[1., 1., 0., eps, 0.3, 0.3, 0., 0.]);
            let comp = Compensation::new(&DMatrix::identity(4, 4), &b, &DMatrix::zeros(2, 4));
            let comp = comp.unwrap();
            let u1 = comp.u1().unwrap();
            assert!(
                (u1 * &b - DMatrix::identity(2, 2)).norm() < 1e-9,
                "{}",
                u1 * &b
            );
            let u2 = comp.u2().unwrap();
            assert!((u2 * &b).norm() < 1e-15, "{}", u2 * &b);
            assert!(
                (u2 * u2.transpose() - DMatrix::identity(2, 2)).norm() < 1e-14,
                "{u2}"
            );
        }
    }

    #[test]
    fn bad_inputs_give_typed_errors() {
        let a = DMatrix::identity(3, 3);
        let k = DMatrix::zeros(2, 3);
        for b in [m(3, 2, &[1., 2., 2., 4., 0., 0.]), DMatrix::zeros(3, 2)] {
            let e = Compensation::new(&a, &b, &k).unwrap_err();
            assert!(matches!(
                e,
                CompensationError::RankDeficient {
                    rows: 3,
                    cols: 2,
                    ..
                }
            ));
        }
        let wide = m(2, 3, &[1., 1., 1., 2., 2., 2.]);
        let e = Compensation::new(&DMatrix::identity(2, 2), &wide, &DMatrix::zeros(3, 2));
        assert_eq!(
            e.unwrap_err(),
            CompensationError::RankDeficient {
                rank: 1,
                rows: 2,
                cols: 3
            }
        );
        let b = m(3, 2, &[1., 0., 0., 1., 0., 0.]);
        let e = Compensation::new(&a, &b, &DMatrix::zeros(3, 2)).unwrap_err();
        assert!(
            matches!(e, CompensationError::ShapeMismatch { what: "K", .. }),
            "{e}"
        );
        let e = Compensation::new(&DMatrix::zeros(3, 2), &b, &k).unwrap_err();
        assert!(
            matches!(e, CompensationError::ShapeMismatch { what: "A", .. }),
            "{e}"
        );
        let e = Compensation::new(&a, &DMatrix::zeros(2, 2), &k).unwrap_err();
        assert!(
            matches!(e, CompensationError::ShapeMismatch { what: "B", .. }),
            "{e}"
        );
        let e = Compensation::new(&a, &(&b * f64::NAN), &k).unwrap_err();
        assert_eq!(e, CompensationError::NonFinite { what: "B" });
        let comp = Compensation::new(&a, &b, &k).unwrap();
        let e = comp.v_for(&DVector::zeros(2)).unwrap_err();
        assert!(matches!(e, CompensationError::ShapeMismatch { .. }), "{e}");
        let e = comp
            .v_for(&DVector::from_element(3, f64::INFINITY))
            .unwrap_err();
        assert_eq!(
            e,
            CompensationError::NonFinite {
                what: "the target p*"
            }
        );
    }
}
