//! Numerical kernels of the stress design in `stress.rs` (Zhao 2018, "Affine formation
//! maneuver control of multiagent systems", IEEE TAC 63(12), stress design by SDP):
//! the null space of the equilibrium matrix, an orthonormal basis Q of range([P 1])^⊥,
//! sorted symmetric eigen-decompositions, and the small semidefinite program
//!
//! ```text
//!   maximize  λ_min(S(c)),   S(c) = Σ_l c_l S_l = Qᵀ Ω(N c) Q,   subject to ‖c‖₂ ≤ 1,
//! ```
//!
//! solved by a primal log-barrier method with damped Newton steps.
//!
//! It is a separate file only to keep `stress.rs` readable. Everything here is
//! deterministic (no randomness, no threads, no hash maps) and does not panic on finite
//! input: decompositions use nalgebra's `try_*` constructors with iteration caps and report
//! failure as `Err(String)`, which `stress.rs` turns into `StressError::NumericalFailure`.

use nalgebra::{Cholesky, DMatrix, DVector, SymmetricEigen, QR, SVD};

/// Barrier parameter growth per outer iteration of the barrier method.
const TAU_GROWTH: f64 = 10.0;
/// Stop when the duality-gap bound ν/τ (ν = r + 1) is below this (‖w‖ = 1, so λ is O(1)).
const GAP_TOL: f64 = 1e-10;
/// Centering stops when half the squared Newton decrement is below this.
const NEWTON_TOL: f64 = 1e-10;
/// Newton steps allowed per centering, and in total.
const MAX_CENTERING_STEPS: usize = 200;
const MAX_TOTAL_STEPS: usize = 3000;

/// Iteration cap for nalgebra's iterative decompositions (they loop forever with cap 0).
fn iteration_cap(dim: usize) -> usize {
    1000 + 200 * dim
}

/// Orthonormal basis (as columns) of the null space of `a`: the right singular vectors whose
/// singular value is at most `rel_tol·σ_max`. `a` is padded with zero rows up to at least a
/// square so that nalgebra's thin SVD returns the full Vᵀ.
pub(super) fn null_space(a: &DMatrix<f64>, rel_tol: f64) -> Result<DMatrix<f64>, String> {
    let (rows, cols) = a.shape();
    if cols == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let mut padded = DMatrix::zeros(rows.max(cols), cols);
    padded.view_mut((0, 0), (rows, cols)).copy_from(a);
    let svd = SVD::try_new(padded, false, true, f64::EPSILON, iteration_cap(cols))
        .ok_or_else(|| format!("the SVD of the {rows}×{cols} equilibrium matrix did not converge"))?;
    let v_t = svd
        .v_t
        .ok_or_else(|| "the SVD returned no right singular vectors".to_string())?;
    let sigma = &svd.singular_values;
    let sigma_max = sigma.iter().fold(0.0_f64, |acc, &s| acc.max(s));
    let tol = rel_tol * sigma_max;
    let null: Vec<usize> = (0..cols).filter(|&i| sigma[i] <= tol).collect();
    Ok(DMatrix::from_fn(cols, null.len(), |row, col| {
        v_t[(null[col], row)]
    }))
}

/// Singular values of `a` (any shape, possibly empty), descending.
pub(super) fn singular_values(a: &DMatrix<f64>) -> Result<Vec<f64>, String> {
    if a.is_empty() {
        return Ok(Vec::new());
    }
    let dim = a.nrows().max(a.ncols());
    let svd = SVD::try_new(a.clone(), false, false, f64::EPSILON, iteration_cap(dim))
        .ok_or_else(|| format!("the SVD of a {}×{} matrix did not converge", a.nrows(), a.ncols()))?;
    Ok(svd.singular_values.iter().copied().collect())
}

/// Orthonormal basis Q (n × (n − q)) of the orthogonal complement of range(`pbar`), where
/// `pbar` is n × q with full column rank: the last n − q columns of the full Householder Q
/// of `pbar` (obtained by applying Qᵀ to the identity).
pub(super) fn complement_basis(pbar: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, q) = pbar.shape();
    if q >= n {
        return DMatrix::zeros(n, 0);
    }
    let qr = QR::new(pbar.clone());
    let mut q_t = DMatrix::identity(n, n);
    qr.q_tr_mul(&mut q_t);
    q_t.rows(q, n - q).transpose()
}

/// Eigenvalues (ascending) and matching unit eigenvectors (columns) of the symmetric part
/// of the square matrix `m`.
pub(super) fn sym_eigen(m: &DMatrix<f64>) -> Result<(Vec<f64>, DMatrix<f64>), String> {
    let n = m.nrows();
    if n == 0 || m.ncols() != n {
        return Ok((Vec::new(), DMatrix::zeros(n, 0)));
    }
    let sym = (m + m.transpose()) * 0.5;
    let eig = SymmetricEigen::try_new(sym, f64::EPSILON, iteration_cap(n))
        .ok_or_else(|| format!("the symmetric eigen-decomposition of a {n}×{n} matrix did not converge"))?;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        eig.eigenvalues[a]
            .total_cmp(&eig.eigenvalues[b])
            .then(a.cmp(&b))
    });
    let values = order.iter().map(|&i| eig.eigenvalues[i]).collect();
    let vectors = DMatrix::from_fn(n, n, |row, col| eig.eigenvectors[(row, order[col])]);
    Ok((values, vectors))
}

/// Eigenvalues (ascending) of the symmetric part of `m`.
pub(super) fn sym_eigenvalues(m: &DMatrix<f64>) -> Result<Vec<f64>, String> {
    sym_eigen(m).map(|(values, _)| values)
}

/// Result of the barrier method.
pub(super) struct SdpSolution {
    /// Coordinates of the stress in the orthonormal stress basis N, ‖c‖ < 1.
    pub c: DVector<f64>,
    /// Certified lower bound: λ_min(S(c)) > t.
    pub t: f64,
    /// Newton steps taken (for diagnostics).
    pub newton_steps: usize,
}

/// The stress SDP: S(c) = G diag(N c) Gᵀ, where column e of `g` is g_e = Qᵀ(e_i − e_j) for
/// edge e = (i, j) (so Qᵀ Ω(w) Q = Σ_e w_e g_e g_eᵀ) and `basis` = N is an orthonormal basis
/// (|E| × k) of the equilibrium stresses.
pub(super) struct StressSdp<'a> {
    g: &'a DMatrix<f64>,
    g_t: DMatrix<f64>,
    basis: &'a DMatrix<f64>,
}

impl<'a> StressSdp<'a> {
    pub(super) fn new(g: &'a DMatrix<f64>, basis: &'a DMatrix<f64>) -> Self {
        StressSdp {
            g,
            g_t: g.transpose(),
            basis,
        }
    }

    /// S(c) = Σ_l c_l S_l = G diag(N c) Gᵀ (symmetrized).
    pub(super) fn gram(&self, c: &DVector<f64>) -> DMatrix<f64> {
        let w = self.basis * c;
        let mut gw = self.g.clone();
        for (mut col, &we) in gw.column_iter_mut().zip(w.iter()) {
            col *= we;
        }
        let s = &gw * &self.g_t;
        (&s + s.transpose()) * 0.5
    }

    /// Barrier φ(c, t) = −τ t − log det(S(c) − tI) − log(1 − ‖c‖²); `None` outside the
    /// strictly feasible set.
    fn barrier(&self, c: &DVector<f64>, t: f64, tau: f64) -> Option<f64> {
        let beta = 1.0 - c.norm_squared();
        if !(beta > 0.0) {
            return None;
        }
        let mut x = self.gram(c);
        for i in 0..x.nrows() {
            x[(i, i)] -= t;
        }
        let chol = Cholesky::new(x)?;
        let value = -tau * t - chol.ln_determinant() - beta.ln();
        value.is_finite().then_some(value)
    }

    /// Gradient and Newton direction of φ at a strictly feasible (c, t), over the k + 1
    /// variables (c, t). With X = S(c) − tI, K = Gᵀ X⁻¹ G and Y = X⁻¹ G:
    /// ∂/∂c_l (−log det X) = −tr(X⁻¹S_l) = −(Nᵀ diag K)_l, ∂/∂t = tr X⁻¹,
    /// ∂²/∂c_l∂c_m = tr(X⁻¹S_l X⁻¹S_m) = (Nᵀ (K∘K) N)_lm, ∂²/∂c_l∂t = −tr(X⁻¹S_l X⁻¹)
    /// = −(Nᵀ colnorm²(Y))_l, ∂²/∂t² = tr X⁻² = ‖X⁻¹‖_F²; plus the terms of −log(1 − ‖c‖²).
    fn newton(
        &self,
        c: &DVector<f64>,
        t: f64,
        tau: f64,
    ) -> Option<(DVector<f64>, DVector<f64>)> {
        let k = c.len();
        let beta = 1.0 - c.norm_squared();
        if !(beta > 0.0) {
            return None;
        }
        let mut x = self.gram(c);
        for i in 0..x.nrows() {
            x[(i, i)] -= t;
        }
        let chol = Cholesky::new(x)?;
        let l = chol.l();
        let z = l.solve_lower_triangular(self.g)?; // L⁻¹ G
        let y = l.tr_solve_lower_triangular(&z)?; // X⁻¹ G
        let x_inv = chol.inverse();
        let kmat = z.tr_mul(&z); // Gᵀ X⁻¹ G
        let d1 = kmat.diagonal();
        let d2 = DVector::from_iterator(y.ncols(), y.column_iter().map(|col| col.norm_squared()));
        let hww = kmat.component_mul(&kmat);
        let hcc = self.basis.tr_mul(&(&hww * self.basis));
        let nd1 = self.basis.tr_mul(&d1);
        let nd2 = self.basis.tr_mul(&d2);

        let mut h = DMatrix::zeros(k + 1, k + 1);
        h.view_mut((0, 0), (k, k)).copy_from(&hcc);
        let mut grad = DVector::zeros(k + 1);
        for i in 0..k {
            for j in 0..k {
                h[(i, j)] += 4.0 * c[i] * c[j] / (beta * beta);
            }
            h[(i, i)] += 2.0 / beta;
            h[(i, k)] = -nd2[i];
            h[(k, i)] = -nd2[i];
            grad[i] = -nd1[i] + 2.0 * c[i] / beta;
        }
        h[(k, k)] = x_inv.norm_squared();
        grad[k] = -tau + x_inv.trace();

        let rhs = -&grad;
        let dir = match Cholesky::new(h.clone()) {
            Some(hc) => hc.solve(&rhs),
            None => {
                // Numerically indefinite Hessian (only near the end of the path): regularize once.
                let scale = h.diagonal().iter().fold(0.0_f64, |a, &v| a.max(v.abs()));
                let mut reg = h;
                for i in 0..=k {
                    reg[(i, i)] += 1e-12 * scale.max(f64::MIN_POSITIVE);
                }
                Cholesky::new(reg)?.solve(&rhs)
            }
        };
        (grad.iter().all(|v| v.is_finite()) && dir.iter().all(|v| v.is_finite()))
            .then_some((grad, dir))
    }

    /// Damped Newton minimization of φ(·; τ) from the strictly feasible (c, t).
    fn center(&self, c: &mut DVector<f64>, t: &mut f64, tau: f64, steps: &mut usize) {
        let k = c.len();
        for _ in 0..MAX_CENTERING_STEPS {
            if *steps >= MAX_TOTAL_STEPS {
                return;
            }
            let Some((grad, dir)) = self.newton(c, *t, tau) else {
                return;
            };
            let dec2 = -grad.dot(&dir);
            if !(dec2.is_finite() && dec2 > 0.0) || 0.5 * dec2 <= NEWTON_TOL {
                return;
            }
            let Some(phi0) = self.barrier(c, *t, tau) else {
                return;
            };
            let dc = dir.rows(0, k).into_owned();
            let dt = dir[k];
            // Inside the quadratic-convergence region of the self-concordant barrier
            // (decrement < 1/4) the full step is feasible and is taken even if roundoff hides
            // the decrease; otherwise backtrack with the Armijo rule.
            let quadratic = dec2 < 0.0625;
            let mut s = 1.0;
            let mut accepted = false;
            for _ in 0..60 {
                let cn = &*c + &dc * s;
                let tn = *t + dt * s;
                if let Some(phi) = self.barrier(&cn, tn, tau) {
                    if (quadratic && s == 1.0) || phi <= phi0 - 0.25 * s * dec2 {
                        *c = cn;
                        *t = tn;
                        accepted = true;
                        break;
                    }
                }
                s *= 0.5;
            }
            *steps += 1;
            if !accepted {
                return;
            }
        }
    }

    /// Maximize t subject to S(c) − tI ≻ 0 and ‖c‖ < 1, following the central path from the
    /// strictly feasible start c = 0, t = −1 until the duality-gap bound (r + 1)/τ < 1e-10.
    /// Always returns a strictly feasible point (the best reached if Newton stalls).
    pub(super) fn solve(&self) -> SdpSolution {
        let k = self.basis.ncols();
        let r = self.g.nrows();
        let mut c = DVector::zeros(k);
        let mut t = -1.0;
        let nu = (r + 1) as f64;
        let mut tau = nu;
        let mut steps = 0;
        loop {
            self.center(&mut c, &mut t, tau, &mut steps);
            if nu / tau <= GAP_TOL || steps >= MAX_TOTAL_STEPS {
                break;
            }
            tau *= TAU_GROWTH;
        }
        SdpSolution {
            c,
            t,
            newton_steps: steps,
        }
    }

    /// λ_min(S(ĉ)) and its eigenvector for the unit vector ĉ = c/‖c‖ (‖w‖ = 1).
    fn unit_lambda_min(&self, c: &DVector<f64>) -> Option<(f64, DVector<f64>)> {
        let norm = c.norm();
        if !(norm > 0.0) {
            return None;
        }
        let (values, vectors) = sym_eigen(&self.gram(&(c / norm))).ok()?;
        let lambda = *values.first()?;
        Some((lambda, vectors.column(0).into_owned()))
    }

    /// Best smallest nontrivial eigenvalue of a unit-norm stress that we can find when no
    /// positive one exists (the sphere problem is not convex): the SDP's direction `hint`, the
    /// ± basis stresses when k is small (exact for a unique stress, k = 1), then projected
    /// supergradient ascent of λ_min on the unit sphere from the best of those.
    pub(super) fn best_unit_lambda(&self, hint: &DVector<f64>) -> Option<f64> {
        let k = self.basis.ncols();
        let mut candidates = Vec::new();
        if hint.norm() > 1e-12 {
            candidates.push(hint / hint.norm());
        }
        if k <= 32 {
            for l in 0..k {
                for sign in [1.0, -1.0] {
                    let mut e = DVector::zeros(k);
                    e[l] = sign;
                    candidates.push(e);
                }
            }
        }
        let mut best: Option<(f64, DVector<f64>, DVector<f64>)> = None;
        for cand in candidates {
            if let Some((lambda, v)) = self.unit_lambda_min(&cand) {
                if best.as_ref().is_none_or(|(b, _, _)| lambda > *b) {
                    best = Some((lambda, cand, v));
                }
            }
        }
        let (mut lambda, mut c, mut v) = best?;
        let mut step = 1.0;
        for _ in 0..100 {
            // Supergradient of λ_min at c: h_l = vᵀ S_l v = Σ_e N_el (g_eᵀ v)².
            let gv = &self.g_t * &v;
            let h = self.basis.tr_mul(&gv.component_mul(&gv));
            let tangent = &h - &c * h.dot(&c);
            let tnorm = tangent.norm();
            if !(tnorm > 1e-14) {
                break;
            }
            let mut improved = false;
            while step > 1e-10 {
                let trial = &c + &tangent * (step / tnorm);
                if let Some((lt, vt)) = self.unit_lambda_min(&trial) {
                    if lt > lambda {
                        lambda = lt;
                        c = &trial / trial.norm();
                        v = vt;
                        improved = true;
                        break;
                    }
                }
                step *= 0.5;
            }
            if !improved {
                break;
            }
        }
        Some(lambda)
    }
}
