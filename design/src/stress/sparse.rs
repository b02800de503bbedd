//! Sparse checks of a stress for large swarms: Ω ⪰ 0, rank(Ω) = n − d − 1 and Ω_ff ≻ 0
//! without any n×n dense matrix or O(n³) decomposition.
//!
//! Why this exists: the dense checks of `stress.rs` (full eigen-decompositions of Ω and
//! Ω_ff) take seconds at n = 1000. Here, with l leaders and f = n − l followers:
//!
//! * Ω_ff ≻ 0 ⇔ its sparse Cholesky factorization (`cholesky.rs`, after the
//!   fill-reducing order of `ordering.rs`) succeeds, and λ_min(Ω_ff) (Lanczos on Ω_ff⁻¹ with that factor) is above the tolerance;
//! * then Ω ⪰ 0 with rank(Ω) = n − d − 1 ⇔ the Schur complement of Ω on d + 1
//!   affinely independent leaders is ⪰ 0 of rank 0 with the rest positive definite
//!   (`schur.rs`, O(d) solves), else by the Schur complement on all the leaders;
//! * λ_max(Ω), λ_max(Ω_ff) and the few largest eigenvalues come from Lanczos on Ω and
//!   Ω_ff, the few smallest nontrivial ones of Ω from shift-invert Lanczos on
//!   (Ω + σI)⁻¹ restricted to range([P 1])^⊥ (σ = 10⁻²·λ_min(Ω_ff)), and the d + 1 trivial
//!   ones from Qᵀ Ω Q (Q an orthonormal basis of range([P 1])).
//!
//! Tolerances are those of the dense check (1e-9 relative to λ_max), so for a valid stress
//! both report the same rank. Cost at n = 1000, |E| ≈ 3000–4000: about 35–50 ms in release
//! mode (see the `thousand_agents` test of `stress/local_tests.rs`). Deterministic (fixed start
//! vectors, no hashing; the independent parts run on two threads, `halves::both`, each
//! computed as it would be alone).

use nalgebra::{DMatrix, DVector};

use super::error::StressError;
use super::halves::both;
use super::lanczos::lanczos;
use super::problem::{numerical, CHECK_TOL};
use super::result::SPECTRUM_FEW;
use super::schur;
use super::sdp;

pub(super) use super::symsparse::SymSparse;

/// The first and last `SPECTRUM_FEW` of an ascending list (all of it if short).
fn ends(values: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let few = SPECTRUM_FEW.min(values.len());
    (
        values[..few].to_vec(),
        values[values.len() - few..].to_vec(),
    )
}

/// Spectrum summary and rank found by [`evaluate`].
pub(super) struct SparseCheck {
    pub eigenvalues: Vec<f64>,
    pub omega_ff_eigenvalues: Vec<f64>,
    pub rank: usize,
}

/// Ω ⪰ 0, rank n − dp − 1 and Ω_ff nonsingular, judged as the dense `evaluate` does (same
/// error order: not PSD, then Ω_ff singular, then the rank). `range` is an orthonormal basis
/// (n × (dp + 1)) of range([P 1]); `followers` ascending.
pub(super) fn evaluate(
    omega: &SymSparse,
    followers: &[usize],
    range: &DMatrix<f64>,
    expected: usize,
) -> Result<SparseCheck, StressError> {
    let n = omega.n;
    let mut is_follower = vec![false; n];
    for &f in followers {
        is_follower[f] = true;
    }
    let leaders: Vec<usize> = (0..n).filter(|&i| !is_follower[i]).collect();
    let ff = omega.principal(followers);
    let nf = followers.len();
    // Phase one on the two cores: Ω_ff's factor and Lanczos on Ω_ff⁻¹ here, Lanczos on
    // Ω and on Ω_ff beside it. Each is computed as it would be alone, and every decision
    // below is taken in the order of the sequential check.
    let (factored, (top, ff_top)) = both(
        || {
            (nf > 0).then(|| {
                ff.cholesky(0.0)
                    .map(|factor| (lanczos(nf, |x| factor.solve_vec(x), |_| {}), factor))
            })
        },
        || {
            (
                lanczos(n, |x| omega.apply(x), |_| {}),
                (nf > 0).then(|| lanczos(nf, |x| ff.apply(x), |_| {})),
            )
        },
    );
    let top = top?;
    let lambda_max = top.last().copied().unwrap_or(0.0).max(0.0);
    let lambda_min_est = top.first().copied().unwrap_or(0.0);
    let max_abs = lambda_max.max(-lambda_min_est);
    let tol = CHECK_TOL * max_abs;
    let not_psd = |min_eig: f64| StressError::NotPsd { min_eig };
    let singular = |min_eig: f64| StressError::SingularOmegaFf {
        min_eig,
        max_eig: max_abs,
    };
    let (factor, ff_values) = match (factored, ff_top) {
        (Some(factored), Some(ff_top)) => {
            let Some((inv, factor)) = factored else {
                if lambda_min_est < -tol {
                    return Err(not_psd(lambda_min_est));
                }
                let est = ff_top?;
                return Err(singular(est.first().copied().unwrap_or(0.0)));
            };
            let inv = inv?;
            let mut smallest: Vec<f64> = inv.iter().rev().map(|&mu| 1.0 / mu).collect();
            smallest.truncate(SPECTRUM_FEW);
            let min_ff = smallest.first().copied().unwrap_or(0.0);
            if sdp::not_above(min_ff, tol) {
                if lambda_min_est < -tol {
                    return Err(not_psd(lambda_min_est));
                }
                return Err(singular(min_ff));
            }
            let ff_top = ff_top?;
            let mut values = smallest;
            if nf > 2 * SPECTRUM_FEW {
                values.extend(ends(&ff_top).1);
            } else {
                values = ff_top;
            }
            (Some(factor), values)
        }
        _ => (None, Vec::new()),
    };

    // Phase two: the rank test here, the smallest nontrivial eigenvalues of Ω beside
    // it (needed only if the rank is right, and then taken in that order).
    let (anchored, trivial) = both(
        || schur::anchored_rank(omega, &leaders, range, tol),
        || trivial_and_smallest(omega, range, ff_values.first().copied()),
    );
    let rank = match anchored.map_err(|e| match e {
        StressError::NotPsd { min_eig } => not_psd(min_eig.min(lambda_min_est)),
        other => other,
    })? {
        Some(rank) => rank,
        None => schur::full_rank(
            omega,
            followers,
            &leaders,
            factor.as_ref(),
            tol,
            lambda_min_est,
        )?,
    };
    if rank != expected {
        return Err(StressError::WrongRank { rank, expected });
    }

    let mut eigenvalues = trivial?;
    eigenvalues.extend(ends(&top).1);
    eigenvalues.sort_by(f64::total_cmp);
    Ok(SparseCheck {
        eigenvalues,
        omega_ff_eigenvalues: ff_values,
        rank,
    })
}

/// The d + 1 trivial eigenvalues (of Qᵀ Ω Q) and the [`SPECTRUM_FEW`] smallest nontrivial
/// ones (shift-invert Lanczos on range([P 1])^⊥) of a valid Ω.
fn trivial_and_smallest(
    omega: &SymSparse,
    range: &DMatrix<f64>,
    min_ff: Option<f64>,
) -> Result<Vec<f64>, StressError> {
    let omega_q = DMatrix::from_columns(
        &range
            .column_iter()
            .map(|c| omega.apply(&c.into_owned()))
            .collect::<Vec<_>>(),
    );
    let mut values = sdp::sym_eigenvalues(&(range.transpose() * omega_q)).map_err(numerical)?;
    let sigma = 1e-2 * min_ff.unwrap_or(1.0).max(f64::MIN_POSITIVE);
    let Some(factor) = omega.cholesky(sigma) else {
        return Ok(values);
    };
    let project = |v: &mut DVector<f64>| {
        let c = range.transpose() * &*v;
        *v -= range * c;
    };
    let inv = lanczos(omega.n, |x| factor.solve_vec(x), project)?;
    values.extend(
        inv.iter()
            .rev()
            .take(SPECTRUM_FEW)
            .map(|&mu| 1.0 / mu - sigma),
    );
    Ok(values)
}

/// max(‖Ω P_c‖/(‖Ω‖_F ‖P_c‖_F), ‖Ω 1‖/(‖Ω‖_F √n)) for Ω scaled to max |entry| = 1 and the
/// centered, normalized positions `pc` (0 for Ω = 0): the relative residual of Ω·[P 1] = 0
/// that the dense check computes, in O(|E| d).
pub(super) fn equilibrium_residual(omega: &SymSparse, pc: &DMatrix<f64>) -> f64 {
    let amax = omega
        .off
        .iter()
        .map(|e| e.2.abs())
        .chain(omega.diag.iter().map(|v| v.abs()))
        .fold(0.0_f64, f64::max);
    if sdp::not_above(amax, 0.0) {
        return if amax == 0.0 { 0.0 } else { f64::NAN };
    }
    let scaled = SymSparse {
        n: omega.n,
        diag: omega.diag.iter().map(|v| v / amax).collect(),
        off: omega
            .off
            .iter()
            .map(|&(i, j, v)| (i, j, v / amax))
            .collect(),
    };
    let fro = (scaled.diag.iter().map(|v| v * v).sum::<f64>()
        + 2.0 * scaled.off.iter().map(|e| e.2 * e.2).sum::<f64>())
    .sqrt();
    let mut res_p2 = 0.0;
    for col in pc.column_iter() {
        res_p2 += scaled.apply(&col.into_owned()).norm_squared();
    }
    let res_p = res_p2.sqrt() / (fro * pc.norm());
    let ones = DVector::from_element(omega.n, 1.0);
    let res_1 = scaled.apply(&ones).norm() / (fro * (omega.n as f64).sqrt());
    res_p.max(res_1)
}
