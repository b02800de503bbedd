//! Continuous algebraic Riccati equations (CARE) of Theorems 1 and 3.
//!
//! The control gain K = −BᵀP needs the stabilizing solution P of
//! PA + AᵀP − PBBᵀP + R₁ = 0 (Theorem 1), and the observer gain F = −QCᵀ needs Q of
//! QAᵀ + AQ − QCᵀCQ + R₂ = 0 (Theorem 3, the dual CARE). This module solves both in pure
//! Rust (nalgebra only, no LAPACK): the matrix sign function of the Hamiltonian by scaled
//! Newton iteration, P from its stable invariant subspace, then Newton–Kleinman
//! refinement. Every result is verified (residual, P = Pᵀ ≻ 0, closed loop Hurwitz) and
//! every failure is a typed [`RiccatiError`]; nothing here panics on bad input.

use nalgebra::linalg::{Cholesky, Schur, LU, SVD};
use nalgebra::{Complex, DMatrix};

/// Stopping tolerance on the relative change of the sign iteration.
const SIGN_TOL: f64 = 1e-13;
/// Maximum number of Newton steps for the matrix sign function.
const SIGN_MAX_ITER: usize = 100;
/// Accepted relative residual of the Riccati equation.
const RESIDUAL_TOL: f64 = 1e-9;
/// Newton–Kleinman refinement steps after the sign-function solve.
const KLEINMAN_STEPS: usize = 3;
/// Largest n for which the n²×n² Kronecker Lyapunov system is formed.
const KRONECKER_MAX_N: usize = 30;
/// Relative tolerance of the PBH rank tests.
const PBH_REL_TOL: f64 = 1e-8;

/// Why a Riccati design (or a PBH test) failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RiccatiError {
    /// A matrix has the wrong shape, e.g. "B has shape 2×3, expected 3 rows … (A is 3×3)".
    #[error("shape mismatch: {what} has {found}, expected {expected}")]
    ShapeMismatch {
        what: &'static str,
        expected: String,
        found: String,
    },
    /// An input holds NaN or ±∞.
    #[error("{what} contains a non-finite entry (NaN or ±∞)")]
    NonFinite { what: &'static str },
    /// The weight R₁ or R₂ is not symmetric positive definite.
    #[error("{name} must be symmetric positive definite")]
    NotSymmetricPositiveDefinite { name: &'static str },
    /// PBH test failed: rank [A − λI, B] < n for a mode with Re λ ≥ 0.
    #[error("(A, B) is not stabilizable: the mode λ = {eigenvalue} of A is not controllable")]
    NotStabilizable { eigenvalue: String },
    /// PBH test failed: rank [A − λI; C] < n for a mode with Re λ ≥ 0.
    #[error("(A, C) is not detectable: the mode λ = {eigenvalue} of A is not observable")]
    NotDetectable { eigenvalue: String },
    /// An iterative stage (sign function, eigenvalues, SVD) did not converge.
    #[error("no convergence: {stage}")]
    NoConvergence { stage: &'static str },
    /// The computed solution does not satisfy the equation to the required accuracy.
    #[error("the Riccati solution is inaccurate: relative residual {relative_residual:.3e} exceeds {RESIDUAL_TOL:e} (ill-conditioned: is an unstable mode nearly uncontrollable/unobservable?)")]
    InaccurateSolution { relative_residual: f64 },
    /// The computed solution is not positive definite.
    #[error("the computed Riccati solution {name} is not positive definite")]
    SolutionNotPositiveDefinite { name: &'static str },
    /// The computed closed loop (A + BK, resp. A + FC) is not Hurwitz.
    #[error("the computed solution is not stabilizing: the closed loop has an eigenvalue with Re λ = {max_real_part:.3e} ≥ 0")]
    NotStabilizing { max_real_part: f64 },
}

/// P with PA + AᵀP − PBBᵀP + R₁ = 0 (P symmetric positive definite, stabilizing) and
/// K = −BᵀP (Theorem 1). Returns (P, K).
pub fn state_feedback(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r1: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>), RiccatiError> {
    let n = check_a(a)?;
    check("B", b, n, Want::Rows)?;
    check("R1", r1, n, Want::Square)?;
    let r1 = check_spd("R1", r1)?;
    check_stabilizable(a, b)?;
    let p = solve_care(a, &(b * b.transpose()), &r1, "P")?;
    let k = -(b.transpose() * &p); // K = −BᵀP (Theorem 1)
    Ok((p, k))
}

/// Q with QAᵀ + AQ − QCᵀCQ + R₂ = 0 and F = −QCᵀ (Theorem 3). Returns (Q, F).
/// It is the dual CARE (A → Aᵀ, B → Cᵀ).
pub fn observer_gain(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    r2: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>), RiccatiError> {
    let n = check_a(a)?;
    check("C", c, n, Want::Cols)?;
    check("R2", r2, n, Want::Square)?;
    let r2 = check_spd("R2", r2)?;
    check_detectable(a, c)?;
    let q = solve_care(&a.transpose(), &(c.transpose() * c), &r2, "Q")?;
    let f = -(&q * c.transpose()); // F = −QCᵀ (Theorem 3)
    Ok((q, f))
}

/// PBH test: rank [A − λI, B] = n for every eigenvalue λ of A with Re λ ≥ 0.
pub fn check_stabilizable(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<(), RiccatiError> {
    let n = check_a(a)?;
    check("B", b, n, Want::Rows)?;
    match pbh_failure(a, b)? {
        None => Ok(()),
        Some(lambda) => Err(RiccatiError::NotStabilizable {
            eigenvalue: fmt_complex(lambda),
        }),
    }
}

/// PBH test: rank [A − λI; C] = n for every eigenvalue λ of A with Re λ ≥ 0.
pub fn check_detectable(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<(), RiccatiError> {
    let n = check_a(a)?;
    check("C", c, n, Want::Cols)?;
    // rank [A − λI; C] = rank [Aᵀ − λ̄I, Cᵀ] (conjugate transpose), so test the dual pair
    // and report the conjugate of the failing mode.
    match pbh_failure(&a.transpose(), &c.transpose())? {
        None => Ok(()),
        Some(mu) => Err(RiccatiError::NotDetectable {
            eigenvalue: fmt_complex(mu.conj()),
        }),
    }
}

// ---------------------------------------------------------------- input checks

/// Which shape a matrix must have, relative to the n×n matrix A.
enum Want {
    Rows,
    Cols,
    Square,
}

/// A must be a non-empty, finite square matrix; returns n.
fn check_a(a: &DMatrix<f64>) -> Result<usize, RiccatiError> {
    if a.is_empty() || !a.is_square() {
        return Err(RiccatiError::ShapeMismatch {
            what: "A",
            expected: "a non-empty square matrix".into(),
            found: format!("shape {}×{}", a.nrows(), a.ncols()),
        });
    }
    check_finite("A", a)?;
    Ok(a.nrows())
}

/// Shape of `m` against A (n×n), then finiteness.
fn check(what: &'static str, m: &DMatrix<f64>, n: usize, want: Want) -> Result<(), RiccatiError> {
    let (r, c) = m.shape();
    let (ok, expected) = match want {
        Want::Rows => (r == n && c > 0, format!("{n} rows and ≥ 1 column")),
        Want::Cols => (c == n && r > 0, format!("{n} columns and ≥ 1 row")),
        Want::Square => (r == n && c == n, format!("shape {n}×{n}")),
    };
    if !ok {
        return Err(RiccatiError::ShapeMismatch {
            what,
            expected: format!("{expected} (A is {n}×{n})"),
            found: format!("shape {r}×{c}"),
        });
    }
    check_finite(what, m)
}

fn check_finite(what: &'static str, m: &DMatrix<f64>) -> Result<(), RiccatiError> {
    if m.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(RiccatiError::NonFinite { what })
    }
}

/// R symmetric (relative tolerance) and positive definite (Cholesky); returns ½(R + Rᵀ).
fn check_spd(name: &'static str, r: &DMatrix<f64>) -> Result<DMatrix<f64>, RiccatiError> {
    let err = RiccatiError::NotSymmetricPositiveDefinite { name };
    if (r - r.transpose()).norm() > 1e-10 * r.norm() {
        return Err(err);
    }
    let sym = (r + r.transpose()) * 0.5;
    Cholesky::new(sym.clone()).map(|_| sym).ok_or(err)
}

// ---------------------------------------------------------------- PBH

fn stuck(stage: &'static str) -> RiccatiError {
    RiccatiError::NoConvergence { stage }
}

/// Eigenvalues via the real Schur form. nalgebra's Schur divides by max |mᵢⱼ| and so
/// fails on the zero matrix (n ≥ 3, e.g. single integrators A = 0): handled directly.
fn eigenvalues(m: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, RiccatiError> {
    if m.iter().all(|&v| v == 0.0) {
        return Ok(vec![Complex::new(0.0, 0.0); m.nrows()]);
    }
    Schur::try_new(m.clone(), f64::EPSILON, 1000 * (m.nrows() + 1))
        .map(|s| s.complex_eigenvalues().iter().copied().collect())
        .ok_or(stuck("the Schur (eigenvalue) iteration did not converge"))
}

/// Largest real part of the eigenvalues of `m` (NaN-free for finite `m`).
fn max_real_part(m: &DMatrix<f64>) -> Result<f64, RiccatiError> {
    Ok(eigenvalues(m)?
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max))
}

/// First eigenvalue λ of A with Re λ ≥ 0 (up to tolerance) at which [A − λI, B] loses rank.
fn pbh_failure(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<Option<Complex<f64>>, RiccatiError> {
    let n = a.nrows();
    let m = b.ncols();
    let a_norm = a.norm();
    let scale = (a_norm * a_norm + b.norm() * b.norm()).sqrt();
    for lambda in eigenvalues(a)? {
        if lambda.re < -PBH_REL_TOL * a_norm {
            continue;
        }
        // [A − λI, B] in complex arithmetic.
        let mut pencil = DMatrix::from_fn(n, n + m, |i, j| {
            Complex::new(if j < n { a[(i, j)] } else { b[(i, j - n)] }, 0.0)
        });
        for i in 0..n {
            pencil[(i, i)] -= lambda;
        }
        let svd = SVD::try_new_unordered(pencil, false, false, f64::EPSILON, 1000 * (n + m + 1))
            .ok_or(stuck("the SVD of the PBH matrix did not converge"))?;
        if svd.singular_values.min() <= PBH_REL_TOL * scale {
            return Ok(Some(lambda));
        }
    }
    Ok(None)
}

/// "1+0i", "0.5-0.866025i": six decimals, trailing zeros trimmed, no "-0".
fn fmt_complex(z: Complex<f64>) -> String {
    fn num(x: f64) -> String {
        let s = format!("{x:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.strip_prefix('-')
            .filter(|t| *t == "0")
            .unwrap_or(s)
            .to_string()
    }
    let im = num(z.im.abs());
    let sign = if z.im < 0.0 && im != "0" { '-' } else { '+' };
    format!("{}{sign}{im}i", num(z.re))
}

// ---------------------------------------------------------------- CARE solver

/// Stabilizing solution X of XA + AᵀX − XGX + R = 0 with G = Gᵀ ⪰ 0, R = Rᵀ ≻ 0.
/// `name` ("P" or "Q") only labels errors.
fn solve_care(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    r: &DMatrix<f64>,
    name: &'static str,
) -> Result<DMatrix<f64>, RiccatiError> {
    let n = a.nrows();
    // Hamiltonian H = [A, −G; −R, −Aᵀ]; H[I; X] = [I; X](A − GX) exactly when X solves the
    // CARE, so X spans the stable invariant subspace, where sign(H) = −I.
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-r));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let w = matrix_sign(h)?;

    // (W + I)[I; X] = 0  ⇒  [W12; W22 + I] X = −[W11 + I; W21] (least squares).
    let w_plus_i = w + DMatrix::identity(2 * n, 2 * n);
    let lhs = w_plus_i.columns(n, n).into_owned();
    let svd = SVD::try_new_unordered(lhs, true, true, f64::EPSILON, 1000 * (n + 1)).ok_or(
        stuck("the SVD of the stable invariant subspace did not converge"),
    )?;
    let (s_min, s_max) = (svd.singular_values.min(), svd.singular_values.max());
    if s_min.is_nan() || s_min <= 1e-12 * s_max {
        return Err(stuck(
            "the stable invariant subspace of the Hamiltonian is not of the form [I; X]",
        ));
    }
    let x = svd
        .solve(&(-w_plus_i.columns(0, n)), 0.0)
        .map_err(|_| stuck("the least-squares solve for the Riccati solution failed"))?;
    let mut x = (&x + x.transpose()) * 0.5;
    let mut res_norm = residual(a, g, r, &x).norm();

    // Newton–Kleinman refinement in correction form: with A_k = A − GX_k solve
    // A_kᵀΔ + ΔA_k = −Res(X_k), X_{k+1} = X_k + Δ; keep a step only if it helps.
    if n <= KRONECKER_MAX_N {
        for _ in 0..KLEINMAN_STEPS {
            if !res_norm.is_finite() || res_norm == 0.0 {
                break;
            }
            let Some(delta) = lyapunov(&(a - g * &x), &residual(a, g, r, &x)) else {
                break;
            };
            let cand = &x + (&delta + delta.transpose()) * 0.5;
            let cand_res = residual(a, g, r, &cand).norm();
            if cand_res.is_nan() || cand_res >= res_norm {
                break;
            }
            x = cand;
            res_norm = cand_res;
        }
    }

    // Verification: relative residual, X ≻ 0, A − GX Hurwitz.
    let scale = r.norm() + 2.0 * (&x * a).norm() + (&x * g * &x).norm();
    let relative_residual = res_norm / scale;
    if relative_residual.is_nan() || relative_residual > RESIDUAL_TOL {
        return Err(RiccatiError::InaccurateSolution { relative_residual });
    }
    if Cholesky::new(x.clone()).is_none() {
        return Err(RiccatiError::SolutionNotPositiveDefinite { name });
    }
    let max_real_part = max_real_part(&(a - g * &x))?;
    if max_real_part.is_nan() || max_real_part >= 0.0 {
        return Err(RiccatiError::NotStabilizing { max_real_part });
    }
    Ok(x)
}

/// Res(X) = XA + AᵀX − XGX + R.
fn residual(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> DMatrix<f64> {
    x * a + a.transpose() * x - x * g * x + r
}

/// sign(Z) by Newton's iteration Z ← (cZ + Z⁻¹/c)/2 with determinant scaling
/// c = |det Z|^(−1/N); scaling is switched off near convergence.
fn matrix_sign(mut z: DMatrix<f64>) -> Result<DMatrix<f64>, RiccatiError> {
    let dim = z.nrows() as f64;
    let mut scaling = true;
    let mut prev_change = f64::INFINITY;
    for _ in 0..SIGN_MAX_ITER {
        let lu = LU::new(z.clone());
        let z_inv = lu.try_inverse().ok_or(stuck(
            "the Hamiltonian is singular (eigenvalue on the imaginary axis)",
        ))?;
        let c = if scaling {
            let diag = lu.lu_internal().diagonal();
            (-diag.iter().map(|u| u.abs().ln()).sum::<f64>() / dim).exp()
        } else {
            1.0
        };
        let next = (&z * c + z_inv / c) * 0.5;
        if !next.iter().all(|v| v.is_finite()) {
            return Err(stuck(
                "the matrix sign iteration diverged (eigenvalue near the imaginary axis)",
            ));
        }
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if change < SIGN_TOL || (change < 1e-8 && change >= prev_change) {
            return Ok(z);
        }
        if change < 1e-2 {
            scaling = false;
        }
        prev_change = change;
    }
    Err(stuck(
        "the matrix sign iteration of the Hamiltonian did not converge in 100 steps",
    ))
}

/// X with AᵀX + XA = −M via the Kronecker system (I ⊗ Aᵀ + Aᵀ ⊗ I) vec X = −vec M
/// (column-major vec). None if the system is singular.
fn lyapunov(a: &DMatrix<f64>, m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let mut l = DMatrix::zeros(n * n, n * n);
    for j in 0..n {
        for i in 0..n {
            for k in 0..n {
                // (I ⊗ Aᵀ): row (j,i) ← X(k,j) with coefficient A(k,i).
                l[(j * n + i, j * n + k)] += a[(k, i)];
                // (Aᵀ ⊗ I): row (j,i) ← X(i,k) with coefficient A(k,j).
                l[(j * n + i, k * n + i)] += a[(k, j)];
            }
        }
    }
    let rhs = DMatrix::from_column_slice(n * n, 1, (-m).as_slice());
    let sol = LU::new(l).solve(&rhs)?;
    sol.iter()
        .all(|v| v.is_finite())
        .then(|| DMatrix::from_column_slice(n, n, sol.as_slice()))
}

#[cfg(test)]
mod tests;
