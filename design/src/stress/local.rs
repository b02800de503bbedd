//! The local stress method for large swarms: Ω = Σ_v Ω_v over the agents v, where Ω_v is a
//! positive semidefinite equilibrium stress of v's closed neighbourhood (v, its neighbours
//! and the graph's edges among them).
//!
//! Why this exists: the global SDP of `stress.rs` needs dense n×n matrices and O(n³) work
//! per Newton step, which is hopeless at n = 1000. Each Ω_v is supported on v's closed
//! neighbourhood, is PSD and satisfies Ω_v·[P 1] = 0 (its restriction annihilates the
//! neighbourhood's [P 1]), so the sum is again a PSD equilibrium stress of the graph; the
//! sum is then checked for rank(Ω) = n − d − 1 and Ω_ff ≻ 0 like any other stress (sparse
//! checks for n > `DENSE_MAX_AGENTS`).
//!
//! Each Ω_v is found with the small SDP machinery of `stress/sdp.rs` on the subframework:
//! with a unique local stress (k = 1, e.g. a wheel) the sign that is PSD is taken; with
//! k > 1 the local SDP maximizes the smallest nontrivial local eigenvalue. That term is
//! used if it is positive definite on range([P_v 1])^⊥ (local rank |N[v]| − d − 1, smallest
//! nontrivial eigenvalue above 1e-8 for ‖w_v‖ = 1) and the neighbourhood has at most 24
//! agents (a hub of degree 300 would need a 300-agent SDP). Otherwise (hubs, wheels
//! whose unique stress is indefinite, lower-rank PSD stresses only) the exact clique
//! construction is used: Ω_v = Σ b_S b_Sᵀ over the (d + 2)-cliques S ∋ v, b_S the affine
//! dependency of S's positions (rank 1, PSD, equilibrium). A neighbourhood with neither
//! contributes nothing. Each Ω_v has ‖w_v‖₂ = 1 and the sum is
//! scaled to ‖w‖₂ = 1. Deterministic: agents in index order, no hashing, no threads.
//!
//! Measured (release mode, 2-core machine shared with another build, `cargo test --release
//! -p common thousand_agents -- --nocapture`): n = 1000 with `stacked_formation(1000, 2, 7)`
//! (2994 edges) designs in ≈ 0.33 s and with `stacked_formation(1000, 3, 7)` (3990 edges) in
//! ≈ 0.39 s, both including the sparse checks (≈ 35–50 ms of it).

use nalgebra::DMatrix;

use super::cliques::adjacency;
use super::error::StressError;
use super::evaluate::evaluate_weights;
use super::problem::{
    centered, diagonal_of, equilibrium_matrix, leaders_span, normalized, numerical,
    omega_from_weights, validate, CHECK_TOL, NULL_SPACE_TOL,
};
use super::result::StressDesign;
use super::sdp;

/// The method's name in `formation.stress_method`.
pub const NAME: &str = "local";
/// One line for the README and error messages.
pub const HELP: &str =
    "a sum of PSD stresses of every agent's closed neighbourhood (small SDPs); any n";

/// The registry's entry point: [`design_stress_local`].
pub fn design(
    positions: &DMatrix<f64>,
    edges: &[(usize, usize)],
    leaders: &[usize],
) -> Result<StressDesign, StressError> {
    design_stress_local(positions, edges, leaders)
}

/// Smallest nontrivial eigenvalue (for ‖w_v‖ = 1) a local stress needs to contribute.
const LOCAL_TOL: f64 = 1e-8;
/// Weights below this fraction of the largest one count as zero when looking for agents
/// that carry no stress.
const ZERO_WEIGHT: f64 = 1e-12;
/// Closed neighbourhoods with more agents than this contribute nothing (their edges are
/// covered by the smaller neighbourhoods of the other ends): a hub of degree 300 would
/// cost a 300-agent SDP.
const LOCAL_MAX_AGENTS: usize = 24;
/// How many unstressed agents an error names.
const NAMED: usize = 10;

/// Design Ω as the sum of PSD stresses of the closed neighbourhoods (see the module doc).
///
/// Same arguments, validation and Assumption 1 check as [`super::design_stress`]; the result
/// has ‖w‖₂ = 1 and passes the same conditions (Ω ⪰ 0, rank n − dp − 1, Ω_ff ≻ 0). Errors
/// say why the method fails: no neighbourhood carries a stress
/// ([`StressError::NoLocalStress`]), some agents carry none
/// ([`StressError::UnstressedAgents`]), or the sum fails a condition
/// ([`StressError::LocalStressFails`], wrapping the condition). The method is sufficient,
/// not necessary: a graph it rejects may still admit a valid stress (try the SDP).
pub fn design_stress_local(
    positions: &DMatrix<f64>,
    edges: &[(usize, usize)],
    leaders: &[usize],
) -> Result<StressDesign, StressError> {
    let prob = validate(positions, edges, leaders)?;
    leaders_span(positions, leaders)?;
    let (n, dp, m) = (prob.n, prob.dp, prob.edges.len());
    if n == dp + 1 {
        return evaluate_weights(vec![0.0; m], vec![0.0; n], &prob, positions, true, None);
    }
    let (mut pc, rms) = centered(&normalized(positions));
    pc /= rms;

    let adj = adjacency(n, &prob.edges);
    let mut w = vec![0.0; m];
    let mut without = 0;
    for v in 0..n {
        let term = neighbourhood_term(&pc, v, &adj)?;
        if term.is_empty() {
            without += 1;
        }
        for (e, x) in term {
            w[e] += x;
        }
    }

    let wmax = w.iter().fold(0.0_f64, |a, &x| a.max(x.abs()));
    if sdp::not_above(wmax, 0.0) {
        return Err(StressError::NoLocalStress { agents: n });
    }
    let mut stressed = vec![false; n];
    for (&(i, j), &x) in prob.edges.iter().zip(&w) {
        if x.abs() > ZERO_WEIGHT * wmax {
            stressed[i] = true;
            stressed[j] = true;
        }
    }
    let unstressed: Vec<usize> = (0..n).filter(|&i| !stressed[i]).collect();
    if !unstressed.is_empty() {
        return Err(StressError::UnstressedAgents {
            count: unstressed.len(),
            first: unstressed.into_iter().take(NAMED).collect(),
        });
    }
    let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
    for x in &mut w {
        *x /= norm;
    }
    let diag = diagonal_of(n, &prob.edges, &w);
    evaluate_weights(w, diag, &prob, positions, false, None).map_err(|e| match e {
        StressError::NotPsd { .. }
        | StressError::WrongRank { .. }
        | StressError::SingularOmegaFf { .. } => StressError::LocalStressFails {
            without,
            agents: n,
            source: Box::new(e),
        },
        other => other,
    })
}

/// The local term of v: a PSD stress of v's closed neighbourhood (v, its neighbours and
/// the graph's edges among them) as (edge, weight) pairs with ‖w_v‖₂ = 1, from the
/// small SDP of [`local_stress`] or else the clique construction of [`clique_stress`];
/// empty if the neighbourhood carries none.
pub(super) fn neighbourhood_term(
    pc: &DMatrix<f64>,
    v: usize,
    adj: &[Vec<(usize, usize)>],
) -> Result<Vec<(usize, f64)>, StressError> {
    let mut nodes: Vec<usize> = adj[v].iter().map(|&(u, _)| u).collect();
    nodes.push(v);
    nodes.sort_unstable();
    let mut local_edges = Vec::new();
    let mut ids = Vec::new();
    for (a, &i) in nodes.iter().enumerate() {
        for &(j, e) in &adj[i] {
            if j > i {
                if let Ok(b) = nodes.binary_search(&j) {
                    local_edges.push((a, b));
                    ids.push(e);
                }
            }
        }
    }
    Ok(match local_stress(pc, &nodes, &local_edges)? {
        Some(wl) => ids.iter().copied().zip(wl).collect(),
        None => clique_stress(pc, v, adj)?,
    })
}

/// The fallback local term of v: Σ b_S b_Sᵀ over the (d + 2)-cliques S ∋ v of the graph
/// (all inside v's closed neighbourhood), b_S the unit affine dependency of the positions
/// of S (Σ b = 0, Σ b p = 0), which is a rank-1 PSD equilibrium stress of S; cliques whose
/// positions do not affinely span R^d are skipped. Returned as (edge, weight) pairs scaled
/// to ‖w_v‖₂ = 1; empty if v is in no such clique.
fn clique_stress(
    pc: &DMatrix<f64>,
    v: usize,
    adj: &[Vec<(usize, usize)>],
) -> Result<Vec<(usize, f64)>, StressError> {
    let dp = pc.ncols();
    let edge = |i: usize, j: usize| {
        adj[i]
            .binary_search_by(|&(u, _)| u.cmp(&j))
            .ok()
            .map(|k| adj[i][k].1)
    };
    let mut cliques = Vec::new();
    let mut stack: Vec<(Vec<usize>, usize)> = vec![(vec![v], 0)];
    while let Some((clique, from)) = stack.pop() {
        if clique.len() == dp + 2 {
            cliques.push(clique);
            continue;
        }
        for (k, &(u, _)) in adj[v].iter().enumerate().skip(from) {
            if clique[1..].iter().all(|&c| edge(c, u).is_some()) {
                let mut next = clique.clone();
                next.push(u);
                stack.push((next, k + 1));
            }
        }
    }
    let mut term: Vec<(usize, f64)> = Vec::new();
    for clique in &cliques {
        let a = DMatrix::from_fn(dp + 1, dp + 2, |r, c| {
            if r < dp {
                pc[(clique[c], r)]
            } else {
                1.0
            }
        });
        let b = sdp::null_space(&a, NULL_SPACE_TOL).map_err(numerical)?;
        if b.ncols() != 1 {
            continue;
        }
        for x in 0..clique.len() {
            for y in (x + 1)..clique.len() {
                if let Some(e) = edge(clique[x], clique[y]) {
                    term.push((e, -b[(x, 0)] * b[(y, 0)]));
                }
            }
        }
    }
    term.sort_by_key(|&(e, _)| e);
    let mut merged: Vec<(usize, f64)> = Vec::new();
    for (e, x) in term {
        match merged.last_mut() {
            Some(last) if last.0 == e => last.1 += x,
            _ => merged.push((e, x)),
        }
    }
    let norm = merged.iter().map(|t| t.1 * t.1).sum::<f64>().sqrt();
    if sdp::not_above(norm, 0.0) {
        return Ok(Vec::new());
    }
    Ok(merged.into_iter().map(|(e, x)| (e, x / norm)).collect())
}

/// A unit-norm PSD stress of the subframework on `nodes` (rows of the centered positions
/// `pc`) with the local `edges` (indices into `nodes`, a < b) that is positive definite on
/// range([P_v 1])^⊥, or `None` if there is none (see the module doc).
fn local_stress(
    pc: &DMatrix<f64>,
    nodes: &[usize],
    edges: &[(usize, usize)],
) -> Result<Option<Vec<f64>>, StressError> {
    let (nl, dp) = (nodes.len(), pc.ncols());
    if nl < dp + 2 || nl > LOCAL_MAX_AGENTS || edges.is_empty() {
        return Ok(None);
    }
    let sub = DMatrix::from_fn(nl, dp, |r, c| pc[(nodes[r], c)]);
    let (mut sc, rms) = centered(&sub);
    if sdp::not_above(rms, 0.0) {
        return Ok(None);
    }
    sc /= rms;
    let sigma = sdp::singular_values(&sc).map_err(numerical)?;
    if sigma.len() < dp || sdp::not_above(sigma[dp - 1], CHECK_TOL * sigma[0]) {
        return Ok(None); // the neighbourhood does not affinely span R^d
    }
    let eq = equilibrium_matrix(&sc, edges);
    let basis = sdp::null_space(&eq, NULL_SPACE_TOL).map_err(numerical)?;
    if basis.ncols() == 0 {
        return Ok(None);
    }
    let mut pbar = DMatrix::from_element(nl, dp + 1, 1.0 / (nl as f64).sqrt());
    pbar.view_mut((0, 0), (nl, dp)).copy_from(&sc);
    let range = sdp::range_basis(&pbar);

    if basis.ncols() == 1 {
        let proj = &range * range.transpose();
        for sign in [1.0, -1.0] {
            let w: Vec<f64> = basis.column(0).iter().map(|&x| sign * x).collect();
            let omega = omega_from_weights(nl, edges, &w);
            let alpha = 1.0 + omega.norm();
            let values = sdp::sym_eigenvalues(&(omega + &proj * alpha)).map_err(numerical)?;
            if values.first().is_some_and(|&l| l > LOCAL_TOL) {
                return Ok(Some(w));
            }
        }
        return Ok(None);
    }
    let problem = sdp::StressSdp::new(nl, edges, &basis, &range);
    let solution = problem.solve();
    let w = &basis * &solution.c;
    let norm = w.norm();
    if sdp::not_above(norm, 1e-12) || sdp::not_above(solution.t, LOCAL_TOL) {
        return Ok(None);
    }
    Ok(Some(w.iter().map(|&x| x / norm).collect()))
}

#[cfg(test)]
#[path = "local_tests.rs"]
mod tests;
