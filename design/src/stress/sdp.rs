//! Numerical kernels of the stress design in `stress.rs` (Zhao 2018, "Affine formation
//! maneuver control of multiagent systems", IEEE TAC 63(12), stress design by SDP):
//! the null space of the equilibrium matrix, an orthonormal basis of range([P 1]),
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

use std::cmp::Ordering;

use nalgebra::{Cholesky, DMatrix, DVector, SymmetricEigen, QR, SVD};

/// Barrier parameter growth per outer iteration of the barrier method; the larger factor is
/// used once a centering needed at most `EASY_CENTERING` Newton steps (late on the path).
const TAU_GROWTH: f64 = 10.0;
const TAU_GROWTH_EASY: f64 = 100.0;
const EASY_CENTERING: usize = 5;
/// Stop when the duality-gap bound ν/τ (ν = r + 1) is below this (‖w‖ = 1, so λ is O(1)).
const GAP_TOL: f64 = 1e-10;
/// Centering stops when half the squared Newton decrement is below this.
const NEWTON_TOL: f64 = 1e-6;
/// Newton steps allowed per centering, and in total.
const MAX_CENTERING_STEPS: usize = 200;
const MAX_TOTAL_STEPS: usize = 3000;

/// `x > y` is false (including when either is NaN): the NaN-safe "not positive enough".
pub(super) fn not_above(x: f64, y: f64) -> bool {
    x.partial_cmp(&y) != Some(Ordering::Greater)
}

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
    let svd =
        SVD::try_new(padded, false, true, f64::EPSILON, iteration_cap(cols)).ok_or_else(|| {
            format!("the SVD of the {rows}×{cols} equilibrium matrix did not converge")
        })?;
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
    let svd = SVD::try_new(a.clone(), false, false, f64::EPSILON, iteration_cap(dim)).ok_or_else(
        || {
            format!(
                "the SVD of a {}×{} matrix did not converge",
                a.nrows(),
                a.ncols()
            )
        },
    )?;
    Ok(svd.singular_values.iter().copied().collect())
}

/// Orthonormal basis (n × q) of range(`pbar`), `pbar` n × q with full column rank (thin
/// Householder QR).
pub(super) fn range_basis(pbar: &DMatrix<f64>) -> DMatrix<f64> {
    if pbar.is_empty() {
        return DMatrix::zeros(pbar.nrows(), 0);
    }
    QR::new(pbar.clone()).q()
}

/// Eigenvalues (ascending) and matching unit eigenvectors (columns) of the symmetric part
/// of the square matrix `m`.
pub(super) fn sym_eigen(m: &DMatrix<f64>) -> Result<(Vec<f64>, DMatrix<f64>), String> {
    let n = m.nrows();
    if n == 0 || m.ncols() != n {
        return Ok((Vec::new(), DMatrix::zeros(n, 0)));
    }
    let sym = m * 0.5 + m.transpose() * 0.5;
    let eig = SymmetricEigen::try_new(sym, f64::EPSILON, iteration_cap(n)).ok_or_else(|| {
        format!("the symmetric eigen-decomposition of a {n}×{n} matrix did not converge")
    })?;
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

/// Gradient, Newton direction and central-path tangent at one point.
struct NewtonStep {
    grad: DVector<f64>,
    dir: DVector<f64>,
    tangent: DVector<f64>,
}

/// Result of the barrier method.
pub(super) struct SdpSolution {
    /// Coordinates of the stress in the orthonormal stress basis N, ‖c‖ < 1.
    pub c: DVector<f64>,
    /// Certified lower bound: λ_min(S(c)) > t.
    pub t: f64,
}

/// The stress SDP over c ∈ R^k, w = N c, in n-space. With Π the orthogonal projector onto
/// range([P 1]) and Q an orthonormal basis of its complement, S(c) = Qᵀ Ω(w) Q and, since
/// Ω(w) Π = 0 for every equilibrium stress,
///
/// ```text
///   X(c, t) = Ω(w) − t (I − Π) + Π = Q (S(c) − tI) Qᵀ + Π,
/// ```
///
/// so X ≻ 0 ⇔ S(c) ≻ tI, log det X = log det(S(c) − tI), and X⁻¹ − Π = Q (S − tI)⁻¹ Qᵀ.
/// Working with X avoids forming Q and keeps each S_l as the sparse Ω_l = Σ_e N_el b_e b_eᵀ
/// (b_e = e_i − e_j), so Gᵀ(S − tI)⁻¹G = Bᵀ(X⁻¹ − Π)B is index arithmetic.
pub(super) struct StressSdp<'a> {
    n: usize,
    /// Edges (i, j), i < j, in the order of the rows of `basis`.
    edges: &'a [(usize, usize)],
    /// N: orthonormal basis (|E| × k) of the equilibrium stresses.
    basis: &'a DMatrix<f64>,
    basis_t: DMatrix<f64>,
    /// Π = P̃P̃ᵀ for an orthonormal basis P̃ of range([P 1]).
    range_proj: DMatrix<f64>,
    /// r = n − d − 1, the size of S(c).
    r: usize,
}

impl<'a> StressSdp<'a> {
    /// `range` is an orthonormal basis (n × (d + 1)) of range([P 1]).
    pub(super) fn new(
        n: usize,
        edges: &'a [(usize, usize)],
        basis: &'a DMatrix<f64>,
        range: &DMatrix<f64>,
    ) -> Self {
        StressSdp {
            n,
            edges,
            basis,
            basis_t: basis.transpose(),
            range_proj: range * range.transpose(),
            r: n.saturating_sub(range.ncols()),
        }
    }

    /// Ω(N c): Ω_ij = −w_ij on edges, Ω_ii = Σ_j w_ij.
    fn omega(&self, c: &DVector<f64>) -> DMatrix<f64> {
        let w = self.basis * c;
        let mut omega = DMatrix::zeros(self.n, self.n);
        for (&(i, j), &wij) in self.edges.iter().zip(w.iter()) {
            omega[(i, j)] -= wij;
            omega[(j, i)] -= wij;
            omega[(i, i)] += wij;
            omega[(j, j)] += wij;
        }
        omega
    }

    /// X(c, t) = Ω(N c) − t (I − Π) + Π.
    fn shifted(&self, c: &DVector<f64>, t: f64) -> DMatrix<f64> {
        let mut x = self.omega(c) + &self.range_proj * (1.0 + t);
        for i in 0..self.n {
            x[(i, i)] -= t;
        }
        x
    }

    /// Barrier φ(c, t) = −τ t − log det(S(c) − tI) − log(1 − ‖c‖²); `None` outside the
    /// strictly feasible set.
    fn barrier(&self, c: &DVector<f64>, t: f64, tau: f64) -> Option<f64> {
        let beta = 1.0 - c.norm_squared();
        if not_above(beta, 0.0) {
            return None;
        }
        let chol = Cholesky::new(self.shifted(c, t))?;
        let value = -tau * t - chol.ln_determinant() - beta.ln();
        value.is_finite().then_some(value)
    }

    /// Gradient and Newton direction of φ at a strictly feasible (c, t), over the k + 1
    /// variables (c, t). With X̂ = S(c) − tI, W = X⁻¹ − Π = Q X̂⁻¹ Qᵀ, U = W B and
    /// K = Bᵀ W B (= Gᵀ X̂⁻¹ G for G = QᵀB):
    /// ∂/∂c_l (−log det X̂) = −tr(X̂⁻¹S_l) = −(Nᵀ diag K)_l, ∂/∂t = tr X̂⁻¹ = tr W,
    /// ∂²/∂c_l∂c_m = tr(X̂⁻¹S_l X̂⁻¹S_m) = (Nᵀ (K∘K) N)_lm,
    /// ∂²/∂c_l∂t = −tr(X̂⁻¹S_l X̂⁻¹) = −(Nᵀ colnorm²(U))_l, ∂²/∂t² = tr X̂⁻² = ‖W‖_F²;
    /// plus the terms of −log(1 − ‖c‖²). Also returns the central-path tangent
    /// dx/dτ = H⁻¹ e_t (from ∇φ = −τ e_t + ∇B(x) = 0).
    fn newton(&self, c: &DVector<f64>, t: f64, tau: f64) -> Option<NewtonStep> {
        let (n, k, m) = (self.n, c.len(), self.edges.len());
        let beta = 1.0 - c.norm_squared();
        if not_above(beta, 0.0) {
            return None;
        }
        let l_inv = Cholesky::new(self.shifted(c, t))?
            .l()
            .solve_lower_triangular(&DMatrix::identity(n, n))?;
        let w = l_inv.transpose() * &l_inv - &self.range_proj; // X⁻¹ − Π
        let mut u = DMatrix::zeros(n, m);
        for (mut col, &(a, b)) in u.column_iter_mut().zip(self.edges) {
            col.copy_from(&(w.column(a) - w.column(b)));
        }
        let kmat = DMatrix::from_fn(m, m, |e, f| {
            let (i, j) = self.edges[e];
            u[(i, f)] - u[(j, f)]
        });
        let d1 = kmat.diagonal();
        let d2 = DVector::from_iterator(m, u.column_iter().map(|col| col.norm_squared()));
        let hww = kmat.component_mul(&kmat);
        let hcc = &self.basis_t * (&hww * self.basis);
        let nd1 = &self.basis_t * &d1;
        let nd2 = &self.basis_t * &d2;

        let mut h = DMatrix::zeros(k + 1, k + 1);
        h.view_mut((0, 0), (k, k))
            .copy_from(&((&hcc + hcc.transpose()) * 0.5));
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
        h[(k, k)] = w.norm_squared();
        grad[k] = -tau + w.trace();

        let hc = match Cholesky::new(h.clone()) {
            Some(hc) => hc,
            None => {
                // Numerically indefinite Hessian (only near the end of the path): regularize once.
                let scale = h.diagonal().iter().fold(0.0_f64, |a, &v| a.max(v.abs()));
                let mut reg = h;
                for i in 0..=k {
                    reg[(i, i)] += 1e-12 * scale.max(f64::MIN_POSITIVE);
                }
                Cholesky::new(reg)?
            }
        };
        let mut rhs = grad.clone();
        rhs.neg_mut();
        let dir = hc.solve(&rhs);
        let mut e_t = DVector::zeros(k + 1);
        e_t[k] = 1.0;
        let tangent = hc.solve(&e_t);
        let finite = |v: &DVector<f64>| v.iter().all(|x| x.is_finite());
        (finite(&grad) && finite(&dir) && finite(&tangent)).then_some(NewtonStep {
            grad,
            dir,
            tangent,
        })
    }

    /// Damped Newton minimization of φ(·; τ) from the strictly feasible (c, t). Returns the
    /// central-path tangent at the final point (if the last Newton system was solved there).
    fn center(
        &self,
        c: &mut DVector<f64>,
        t: &mut f64,
        tau: f64,
        steps: &mut usize,
    ) -> Option<DVector<f64>> {
        let k = c.len();
        for _ in 0..MAX_CENTERING_STEPS {
            if *steps >= MAX_TOTAL_STEPS {
                return None;
            }
            let step = self.newton(c, *t, tau)?;
            let dec2 = -step.grad.dot(&step.dir);
            if !(dec2.is_finite() && dec2 > 0.0) {
                return None;
            }
            if 0.5 * dec2 <= NEWTON_TOL {
                return Some(step.tangent);
            }
            let phi0 = self.barrier(c, *t, tau)?;
            let dc = step.dir.rows(0, k).into_owned();
            let dt = step.dir[k];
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
                return None;
            }
        }
        None
    }

    /// Predictor: move the centered point along the central-path tangent towards τ_next,
    /// halving the step until the point is strictly feasible and lowers φ(·; τ_next).
    fn predict(
        &self,
        c: &mut DVector<f64>,
        t: &mut f64,
        tangent: &DVector<f64>,
        delta_tau: f64,
        tau_next: f64,
    ) {
        let k = c.len();
        let Some(phi0) = self.barrier(c, *t, tau_next) else {
            return;
        };
        let mut s = delta_tau;
        for _ in 0..30 {
            let cn = &*c + tangent.rows(0, k) * s;
            let tn = *t + tangent[k] * s;
            if let Some(phi) = self.barrier(&cn, tn, tau_next) {
                if phi < phi0 {
                    *c = cn;
                    *t = tn;
                    return;
                }
            }
            s *= 0.5;
        }
    }

    /// Maximize t subject to S(c) − tI ≻ 0 and ‖c‖ < 1, following the central path from the
    /// strictly feasible start c = 0, t = −1 until the duality-gap bound (r + 1)/τ < 1e-10
    /// (r = n − d − 1 is the size of S, plus 1 for the ball). Always returns a strictly
    /// feasible point (the best reached if Newton stalls).
    pub(super) fn solve(&self) -> SdpSolution {
        let k = self.basis.ncols();
        let mut c = DVector::zeros(k);
        let mut t = -1.0;
        let nu = (self.r + 1) as f64;
        let mut tau = nu;
        let mut steps = 0;
        loop {
            let before = steps;
            let tangent = self.center(&mut c, &mut t, tau, &mut steps);
            if nu / tau <= GAP_TOL || steps >= MAX_TOTAL_STEPS {
                break;
            }
            let growth = if steps - before <= EASY_CENTERING {
                TAU_GROWTH_EASY
            } else {
                TAU_GROWTH
            };
            // Do not overshoot the target gap by more than one factor of 10.
            let tau_next = (tau * growth)
                .min(10.0 * nu / GAP_TOL)
                .max(tau * TAU_GROWTH);
            if let Some(tangent) = tangent {
                self.predict(&mut c, &mut t, &tangent, tau_next - tau, tau_next);
            }
            tau = tau_next;
        }
        SdpSolution { c, t }
    }

    /// λ_min(S(ĉ)) and its eigenvector (in n-space, orthogonal to range([P 1])) for the unit
    /// vector ĉ = c/‖c‖ (‖w‖ = 1): the smallest eigenpair of Ω + αΠ with α above λ_max(Ω).
    fn unit_lambda_min(&self, c: &DVector<f64>) -> Option<(f64, DVector<f64>)> {
        let norm = c.norm();
        if not_above(norm, 0.0) {
            return None;
        }
        let omega = self.omega(&(c / norm));
        let alpha = 1.0 + omega.norm();
        let (values, vectors) = sym_eigen(&(omega + &self.range_proj * alpha)).ok()?;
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
            // Supergradient of λ_min at c: h_l = vᵀ Ω_l v = Σ_e N_el (v_i − v_j)².
            let dv = DVector::from_iterator(
                self.edges.len(),
                self.edges.iter().map(|&(i, j)| (v[i] - v[j]).powi(2)),
            );
            let h = &self.basis_t * dv;
            let tangent = &h - &c * h.dot(&c);
            let tnorm = tangent.norm();
            if not_above(tnorm, 1e-14) {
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
