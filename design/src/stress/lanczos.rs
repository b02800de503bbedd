//! Lanczos with full reorthogonalization: the few extreme eigenvalues (and, for the
//! conditioning of a stress, their eigenvectors) of a large sparse symmetric operator.
//!
//! Why this exists: the sparse checks of `sparse.rs` and the conditioning of
//! `conditioned.rs` need λ_min and λ_max of Ω_ff (the smallest through Ω_ff⁻¹ with a
//! sparse Cholesky factor) without an n×n matrix. Deterministic: a fixed start vector.

use nalgebra::{DMatrix, DVector};

use super::error::StressError;
use super::problem::numerical;
use super::sdp;

/// Lanczos steps (with full reorthogonalization) per spectrum estimate.
pub(super) const LANCZOS_STEPS: usize = 80;

/// The Krylov basis and tridiagonal of up to `steps` Lanczos steps.
struct Krylov {
    basis: Vec<DVector<f64>>,
    tri: DMatrix<f64>,
}

fn krylov(
    dim: usize,
    steps: usize,
    apply: impl Fn(&DVector<f64>) -> DVector<f64>,
    project: impl Fn(&mut DVector<f64>),
) -> Option<Krylov> {
    let mut v = DVector::from_fn(dim, |i, _| {
        1.0 + ((i as u64).wrapping_mul(2_654_435_761) % 1000) as f64 / 1000.0
    });
    project(&mut v);
    let norm = v.norm();
    if sdp::not_above(norm, 0.0) {
        return None;
    }
    v /= norm;
    let mut basis: Vec<DVector<f64>> = vec![v];
    let (mut alpha, mut beta) = (Vec::new(), Vec::new());
    let mut scale = 0.0_f64;
    for k in 0..steps.min(dim) {
        let mut w = apply(&basis[k]);
        project(&mut w);
        let a = basis[k].dot(&w);
        alpha.push(a);
        for _ in 0..2 {
            for q in &basis {
                let c = q.dot(&w);
                w.axpy(-c, q, 1.0);
            }
        }
        let b = w.norm();
        scale = scale.max(a.abs()).max(b);
        if !b.is_finite() || b <= 1e-13 * scale || k + 1 == steps.min(dim) {
            break;
        }
        beta.push(b);
        basis.push(w / b);
    }
    let m = alpha.len();
    basis.truncate(m);
    let tri = DMatrix::from_fn(m, m, |r, c| {
        if r == c {
            alpha[r]
        } else if r + 1 == c {
            beta[r]
        } else if c + 1 == r {
            beta[c]
        } else {
            0.0
        }
    });
    Some(Krylov { basis, tri })
}

/// Ritz values (ascending) of `apply` after up to [`LANCZOS_STEPS`] Lanczos steps from a
/// fixed start vector; `project` keeps the iterates in an invariant subspace (identity if
/// none). Exact when the dimension is at most the steps.
pub(super) fn lanczos(
    dim: usize,
    apply: impl Fn(&DVector<f64>) -> DVector<f64>,
    project: impl Fn(&mut DVector<f64>),
) -> Result<Vec<f64>, StressError> {
    match krylov(dim, LANCZOS_STEPS, apply, project) {
        None => Ok(Vec::new()),
        Some(k) => sdp::sym_eigenvalues(&k.tri).map_err(numerical),
    }
}

/// Ritz pairs of `apply` after up to `steps` Lanczos steps: all the values ascending,
/// and the unit vectors (length `dim`) of the `keep` largest of them (of all of them
/// if fewer), in the same order — only those are formed (at 9,000 rows each Ritz vector
/// is `steps` axpys, and the conditioning keeps 4 of 40).
pub(super) fn lanczos_pairs(
    dim: usize,
    steps: usize,
    keep: usize,
    apply: impl Fn(&DVector<f64>) -> DVector<f64>,
) -> Result<(Vec<f64>, Vec<DVector<f64>>), StressError> {
    let Some(k) = krylov(dim, steps, apply, |_| {}) else {
        return Ok((Vec::new(), Vec::new()));
    };
    let (values, s) = sdp::sym_eigen(&k.tri).map_err(numerical)?;
    let vectors = (values.len().saturating_sub(keep)..values.len())
        .map(|q| {
            let mut x = DVector::zeros(dim);
            for (j, b) in k.basis.iter().enumerate() {
                x.axpy(s[(j, q)], b, 1.0);
            }
            x
        })
        .collect();
    Ok((values, vectors))
}
