//! Ω ⪰ 0 and rank(Ω) = n − d − 1 for a large sparse stress whose Ω_ff ≻ 0 is known:
//! by the Schur complement on d + 1 anchor leaders (cheap), else on all the leaders.
//!
//! Why this exists: the Schur complement on all l leaders, S = Ω_ll − Ω_lf Ω_ff⁻¹ Ω_fl,
//! costs l sparse solves, an f×l dense block and an l×l eigen-decomposition; with a tenth
//! of 10,000 agents as leaders that was 1000 solves, 72 MB and seconds per check.
//!
//! The anchored test. Let A be d + 1 affinely independent leaders (rows of an orthonormal
//! basis Q of range([P 1]) that are linearly independent, picked greedily for the best
//! conditioned such rows), R the other n − d − 1 agents, and Ω·[P 1] ≈ 0 (checked
//! before). Then Ω ⪰ 0 with rank n − d − 1 ⇔ Ω_RR ≻ 0 and S_A = Ω_AA − Ω_AR Ω_RR⁻¹ Ω_RA
//! ⪰ 0 with rank 0. (⇐: rank Ω = rank Ω_RR + rank S_A = n − d − 1, and Ω ⪰ 0 as both
//! blocks of its block-LDLᵀ are. ⇒: every x ∈ ker Ω = range([P 1]) gives S_A x_A = 0 and
//! the x_A span R^{d+1}, so S_A = 0; a z with z_A = 0 and zᵀΩz = 0 is in ker Ω and
//! vanishes on A, so z = 0: Ω_RR ≻ 0.) In floating point: Ω_RR is factored (sparse
//! Cholesky) and its λ_min found by Lanczos on Ω_RR⁻¹; if it is above the tolerance
//! (1e-9·λ_max, the dense check's), the rank is |R| + #(eigenvalues of S_A above it) and a
//! negative eigenvalue of S_A below −tol means Ω is not PSD — the same decisions as the
//! full complement, whose rank is f + rank(S) = |R| + rank(S_A) when Ω_RR is nonsingular.
//! If Ω_RR is not positive definite beyond the tolerance, the full complement decides
//! (and names the failure), as before. Cost: two sparse Cholesky factors, ~80 solves.

use nalgebra::DMatrix;

use super::error::StressError;
use super::lanczos::lanczos;
use super::problem::numerical;
use super::sdp;
use super::symsparse::{Factor, SymSparse};

/// Leaders below which the full complement is as cheap as the anchored one.
const ANCHOR_FROM: usize = 64;
/// Anchors per dimension of range([P 1]): d + 1 affinely independent ones, then spread
/// ones up to SPREAD·(d + 1), which keeps λ_min(Ω_RR) well above the tolerance (with d + 1
/// anchors alone it was 4·10⁻⁸·λ_max at 2000 agents, too close to 10⁻⁹).
const SPREAD: usize = 16;

/// d + 1 leaders whose rows of `range` (n × (d + 1), orthonormal columns) are the best
/// conditioned (greedy pivoting on the residual norm), or `None` if they do not span.
fn anchors(range: &DMatrix<f64>, leaders: &[usize]) -> Option<Vec<usize>> {
    let k = range.ncols();
    let mut rows: Vec<Vec<f64>> = leaders
        .iter()
        .map(|&i| range.row(i).iter().copied().collect())
        .collect();
    let scale = rows
        .iter()
        .map(|r| r.iter().map(|x| x * x).sum::<f64>())
        .fold(0.0, f64::max)
        .sqrt();
    let mut picked = Vec::with_capacity(k);
    for _ in 0..k {
        let (best, norm) = rows
            .iter()
            .enumerate()
            .map(|(a, r)| (a, r.iter().map(|x| x * x).sum::<f64>().sqrt()))
            .fold((0, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        if norm.partial_cmp(&(1e-6 * scale)) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let pivot: Vec<f64> = rows[best].iter().map(|x| x / norm).collect();
        for r in &mut rows {
            let c: f64 = r.iter().zip(&pivot).map(|(a, b)| a * b).sum();
            for (x, p) in r.iter_mut().zip(&pivot) {
                *x -= c * p;
            }
        }
        picked.push(leaders[best]);
    }
    // Then spread: farthest-point sampling over the leaders' rows of `range` (an affine
    // image of their positions), so that Ω_RR is held at many places.
    let dist = |a: usize, b: usize| -> f64 {
        range
            .row(a)
            .iter()
            .zip(range.row(b).iter())
            .map(|(x, y)| (x - y) * (x - y))
            .sum()
    };
    let mut near: Vec<f64> = leaders
        .iter()
        .map(|&i| {
            picked
                .iter()
                .map(|&a| dist(i, a))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    while picked.len() < (SPREAD * k).min(leaders.len()) {
        let (best, _) =
            near.iter().enumerate().fold(
                (0, -1.0),
                |acc, (a, &d)| if d > acc.1 { (a, d) } else { acc },
            );
        let chosen = leaders[best];
        picked.push(chosen);
        for (a, &i) in leaders.iter().enumerate() {
            near[a] = near[a].min(dist(i, chosen));
        }
    }
    picked.sort_unstable();
    picked.dedup();
    Some(picked)
}

/// The rank of Ω by the anchored test (module doc): `Ok(Some(rank))` when decided,
/// `Err(NotPsd)` when S_A has an eigenvalue below −`tol`, `Ok(None)` when Ω_RR is not
/// positive definite beyond `tol` or there are too few leaders to gain anything.
pub(super) fn anchored_rank(
    omega: &SymSparse,
    leaders: &[usize],
    range: &DMatrix<f64>,
    tol: f64,
) -> Result<Option<usize>, StressError> {
    let n = omega.n;
    if leaders.len() < ANCHOR_FROM {
        return Ok(None);
    }
    let Some(anchor) = anchors(range, leaders) else {
        return Ok(None);
    };
    let mut is_anchor = vec![false; n];
    for &a in &anchor {
        is_anchor[a] = true;
    }
    let rest: Vec<usize> = (0..n).filter(|&i| !is_anchor[i]).collect();
    let rr = omega.principal(&rest);
    let Some(factor) = rr.cholesky(0.0) else {
        return Ok(None);
    };
    let inv = lanczos(rr.n, |x| factor.solve_vec(x), |_| {})?;
    let min_rr = inv.last().map_or(0.0, |&mu| 1.0 / mu);
    if sdp::not_above(min_rr, tol) {
        return Ok(None);
    }
    let k = anchor.len();
    let mut at_a = vec![usize::MAX; n];
    for (a, &i) in anchor.iter().enumerate() {
        at_a[i] = a;
    }
    let mut at_r = vec![usize::MAX; n];
    for (r, &i) in rest.iter().enumerate() {
        at_r[i] = r;
    }
    let mut s = DMatrix::from_fn(
        k,
        k,
        |a, b| if a == b { omega.diag[anchor[a]] } else { 0.0 },
    );
    let mut ra = DMatrix::zeros(rest.len(), k);
    for &(i, j, v) in &omega.off {
        match (at_a[i], at_a[j]) {
            (usize::MAX, usize::MAX) => {}
            (a, usize::MAX) => ra[(at_r[j], a)] += v,
            (usize::MAX, b) => ra[(at_r[i], b)] += v,
            (a, b) => {
                s[(a, b)] += v;
                s[(b, a)] += v;
            }
        }
    }
    let x = factor.solve(&ra);
    s -= ra.transpose() * &x;
    let (values, vectors) = sdp::sym_eigen(&s).map_err(numerical)?;
    if let Some(&min_s) = values.first() {
        if min_s < -tol {
            let y = vectors.column(0);
            let bound = min_s / (1.0 + (&x * y).norm_squared());
            return Err(StressError::NotPsd { min_eig: bound });
        }
    }
    Ok(Some(
        rest.len() + values.iter().filter(|&&v| v > tol).count(),
    ))
}

/// The rank of Ω from the Schur complement on all the leaders, S = Ω_ll − Ω_lf Ω_ff⁻¹
/// Ω_fl, with `factor` the Cholesky factor of Ω_ff (`None` without followers):
/// f + rank(S), or `NotPsd` if S has an eigenvalue below −`tol`.
pub(super) fn full_rank(
    omega: &SymSparse,
    followers: &[usize],
    leaders: &[usize],
    factor: Option<&Factor>,
    tol: f64,
    lambda_min_est: f64,
) -> Result<usize, StressError> {
    let n = omega.n;
    let (l, nf) = (leaders.len(), followers.len());
    let mut at = vec![usize::MAX; n];
    for (k, &i) in leaders.iter().enumerate() {
        at[i] = k;
    }
    let mut at_f = vec![usize::MAX; n];
    for (k, &i) in followers.iter().enumerate() {
        at_f[i] = k;
    }
    let mut s = DMatrix::from_fn(
        l,
        l,
        |a, b| if a == b { omega.diag[leaders[a]] } else { 0.0 },
    );
    let mut fl = DMatrix::zeros(nf, l);
    for &(i, j, v) in &omega.off {
        match (at[i], at[j]) {
            (usize::MAX, usize::MAX) => {}
            (a, usize::MAX) => fl[(at_f[j], a)] += v,
            (usize::MAX, b) => fl[(at_f[i], b)] += v,
            (a, b) => {
                s[(a, b)] += v;
                s[(b, a)] += v;
            }
        }
    }
    let x = match factor {
        Some(f) => f.solve(&fl),
        None => DMatrix::zeros(0, l),
    };
    s -= fl.transpose() * &x;
    let (s_values, s_vectors) = sdp::sym_eigen(&s).map_err(numerical)?;
    if let Some(&min_s) = s_values.first() {
        if min_s < -tol {
            // y = eigenvector of S, x = [−Ω_ff⁻¹Ω_fl y; y]: xᵀΩx/‖x‖² = min_s/‖x‖² ≥ λ_min(Ω).
            let y = s_vectors.column(0);
            let bound = min_s / (1.0 + (&x * y).norm_squared());
            return Err(StressError::NotPsd {
                min_eig: bound.min(lambda_min_est),
            });
        }
    }
    Ok(nf + s_values.iter().filter(|&&v| v > tol).count())
}

#[cfg(test)]
#[path = "schur_tests.rs"]
mod tests;
