//! Closed-form local stresses: one rank-1 term per (d + 2)-clique of the graph.
//!
//! Why this exists: d + 2 points in general position in R^d have exactly one affine
//! dependency b (Σ bₓ = 0, Σ bₓ pₓ = 0), the null vector of the (d + 1)×(d + 2) matrix
//! [P_Sᵀ; 1ᵀ]. Then Ω_S = b bᵀ is a PSD equilibrium stress of the clique S (Ω_S·[P 1] = 0)
//! whose off-diagonal entries bₓb_y sit on the clique's edges, so it is a stress of the
//! graph: wₓᵧ = −bₓb_y, and Ω_xx = bₓ² = Σ_y wₓᵧ. No SDP is needed: a 3×4 (2-D) or
//! 4×5 (3-D) null space per clique. The Delaunay graph with the far diagonal of every
//! two adjacent triangles has a 4-clique for every interior edge, so these terms alone
//! cover it. Terms are listed in a fixed order (cliques by their sorted agents).

use nalgebra::DMatrix;

use super::error::StressError;
use super::halves::both;
use super::problem::{numerical, NULL_SPACE_TOL};
use super::sdp;

/// One PSD equilibrium stress supported on a few agents: its agents (ascending), and
/// its entries on the graph's edges (edge index, weight wᵢⱼ), with ‖w‖₂ = 1 over the
/// weights for a clique term normalized by ‖b‖ = 1.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Term {
    pub agents: Vec<usize>,
    pub entries: Vec<(usize, f64)>,
    /// The affine dependency b of a clique term (Ω_S = b bᵀ, in the order of
    /// `agents`); empty for a term that is not rank 1.
    pub b: Vec<f64>,
}

/// The adjacency of the (validated, i < j) edges: for every agent its neighbours
/// ascending with the edge index.
pub(super) fn adjacency(n: usize, edges: &[(usize, usize)]) -> Vec<Vec<(usize, usize)>> {
    let mut adj: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
    for (e, &(i, j)) in edges.iter().enumerate() {
        adj[i].push((j, e));
        adj[j].push((i, e));
    }
    for list in &mut adj {
        list.sort_unstable();
    }
    adj
}

fn edge_of(adj: &[Vec<(usize, usize)>], i: usize, j: usize) -> Option<usize> {
    adj[i]
        .binary_search_by(|&(u, _)| u.cmp(&j))
        .ok()
        .map(|k| adj[i][k].1)
}

/// Every (dp + 2)-clique of the graph, each as its agents ascending, in lexicographic
/// order. `cap` bounds the count (a dense graph has very many): `None` past it.
pub(super) fn cliques(
    adj: &[Vec<(usize, usize)>],
    dp: usize,
    cap: usize,
) -> Option<Vec<Vec<usize>>> {
    let size = dp + 2;
    let mut out = Vec::new();
    let mut stack: Vec<usize> = Vec::with_capacity(size);
    // Extend `stack` (ascending) by candidates larger than its last agent that are
    // adjacent to every agent of it.
    fn grow(
        adj: &[Vec<(usize, usize)>],
        size: usize,
        stack: &mut Vec<usize>,
        candidates: &[usize],
        out: &mut Vec<Vec<usize>>,
        cap: usize,
    ) -> bool {
        if stack.len() == size {
            out.push(stack.clone());
            return out.len() <= cap;
        }
        for (k, &c) in candidates.iter().enumerate() {
            let next: Vec<usize> = candidates[k + 1..]
                .iter()
                .copied()
                .filter(|&x| edge_of(adj, c, x).is_some())
                .collect();
            if stack.len() + 1 + next.len() < size {
                continue;
            }
            stack.push(c);
            let go_on = grow(adj, size, stack, &next, out, cap);
            stack.pop();
            if !go_on {
                return false;
            }
        }
        true
    }
    for v in 0..adj.len() {
        let higher: Vec<usize> = adj[v].iter().map(|&(u, _)| u).filter(|&u| u > v).collect();
        stack.push(v);
        let go_on = grow(adj, size, &mut stack, &higher, &mut out, cap);
        stack.pop();
        if !go_on {
            return None;
        }
    }
    Some(out)
}

/// The rank-1 term b bᵀ of a clique (agents ascending) of the centered, unit-RMS
/// positions `pc`, or `None` if its positions do not affinely span R^dp (then it has
/// more than one dependency, or a degenerate one).
pub(super) fn clique_term(
    pc: &DMatrix<f64>,
    adj: &[Vec<(usize, usize)>],
    clique: &[usize],
) -> Result<Option<Term>, StressError> {
    let b = match planar_dependency(pc, clique) {
        Some(b) => b,
        None => match svd_dependency(pc, clique)? {
            Some(b) => b,
            None => return Ok(None),
        },
    };
    let mut entries = Vec::with_capacity(clique.len() * (clique.len() - 1) / 2);
    for x in 0..clique.len() {
        for y in (x + 1)..clique.len() {
            let Some(e) = edge_of(adj, clique[x], clique[y]) else {
                return Ok(None);
            };
            entries.push((e, -b[x] * b[y]));
        }
    }
    entries.sort_by_key(|&(e, _)| e);
    Ok(Some(Term {
        agents: clique.to_vec(),
        entries,
        b,
    }))
}

/// The unit dependency of a planar 4-clique in closed form, when its points clearly
/// span the plane: bₖ = (−1)ᵏ det of [P_Sᵀ; 1ᵀ] without column k, i.e. twice the signed
/// area of the triangle of the other three points (Σ b = 0 and Σ b p = 0 by the
/// cofactor expansion of a matrix with a repeated row). `None` when d ≠ 2 or the points
/// are near enough to collinear that the SVD of [`svd_dependency`] decides.
///
/// Why: at 10,000 agents the graph has 63,569 (Delaunay) to 758,341 (knn, k = 18)
/// 4-cliques, and an SVD each was ~10 % of the design's CPU (`perf`, issue 21.5).
/// The test: with A = [P_Sᵀ; 1ᵀ] (3×4) and G = A Aᵀ, ‖b‖² = det G = (σ₁σ₂σ₃)²
/// (Cauchy–Binet), σ₁ ≤ √tr G ≤ √3 σ₁ and σ₁σ₂ ≤ √e₂(G) ≤ √3 σ₁σ₂ (e₂ the sum of the
/// principal 2×2 minors), so r = ‖b‖/√(e₂ tr G) ≥ σ₃/(3σ₁). With r > 10⁻⁶ (and e₂ far from cancellation) A has
/// rank 3 far beyond the SVD's relative threshold of 10⁻¹⁰, so both decide alike.
fn planar_dependency(pc: &DMatrix<f64>, clique: &[usize]) -> Option<Vec<f64>> {
    if pc.ncols() != 2 || clique.len() != 4 {
        return None;
    }
    let p: Vec<[f64; 2]> = clique.iter().map(|&a| [pc[(a, 0)], pc[(a, 1)]]).collect();
    // Twice the signed area of (pᵢ, pⱼ, pₗ), from differences (translation-free).
    let cross = |i: usize, j: usize, l: usize| {
        let (u, v) = (
            [p[j][0] - p[i][0], p[j][1] - p[i][1]],
            [p[l][0] - p[i][0], p[l][1] - p[i][1]],
        );
        u[0] * v[1] - u[1] * v[0]
    };
    let b = [
        cross(1, 2, 3),
        -cross(0, 2, 3),
        cross(0, 1, 3),
        -cross(0, 1, 2),
    ];
    let (mut sxx, mut sxy, mut syy, mut sx, mut sy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for q in &p {
        sxx += q[0] * q[0];
        sxy += q[0] * q[1];
        syy += q[1] * q[1];
        sx += q[0];
        sy += q[1];
    }
    let trace = sxx + syy + 4.0;
    let e2 = (sxx * syy - sxy * sxy) + (4.0 * sxx - sx * sx) + (4.0 * syy - sy * sy);
    let norm = b.iter().map(|x| x * x).sum::<f64>().sqrt();
    let clear = e2 > 1e-8 * trace * trace && norm > 1e-6 * (e2 * trace).sqrt();
    clear.then(|| b.iter().map(|x| x / norm).collect())
}

/// The unit dependency of a clique by the SVD of [P_Sᵀ; 1ᵀ], or `None` if its positions
/// do not affinely span R^dp (more than one dependency, or a degenerate one).
fn svd_dependency(pc: &DMatrix<f64>, clique: &[usize]) -> Result<Option<Vec<f64>>, StressError> {
    let dp = pc.ncols();
    let a = DMatrix::from_fn(dp + 1, clique.len(), |r, c| {
        if r < dp {
            pc[(clique[c], r)]
        } else {
            1.0
        }
    });
    let basis = sdp::null_space(&a, NULL_SPACE_TOL).map_err(numerical)?;
    if basis.ncols() != 1 {
        return Ok(None);
    }
    let b: Vec<f64> = basis.column(0).iter().copied().collect();
    let norm = b.iter().map(|x| x * x).sum::<f64>().sqrt();
    if sdp::not_above(norm, 0.0) {
        return Ok(None);
    }
    Ok(Some(b.iter().map(|x| x / norm).collect()))
}

/// The clique terms of the graph (at most `cap` cliques looked at) and the agents that
/// no term covers, ascending.
pub(super) fn clique_terms(
    pc: &DMatrix<f64>,
    adj: &[Vec<(usize, usize)>],
    cap: usize,
) -> Result<(Vec<Term>, Vec<usize>), StressError> {
    let n = adj.len();
    let found = cliques(adj, pc.ncols(), cap).unwrap_or_default();
    // The two halves of the cliques on the two cores; the first error in clique order
    // is the one returned, as one after another.
    let (first, second) = found.split_at(found.len() / 2);
    let of = |part: &[Vec<usize>]| {
        part.iter()
            .map(|clique| clique_term(pc, adj, clique))
            .collect::<Result<Vec<Option<Term>>, StressError>>()
    };
    let (first, second) = both(|| of(first), || of(second));
    let mut terms = Vec::with_capacity(found.len());
    let mut covered = vec![false; n];
    for t in first?.into_iter().chain(second?).flatten() {
        for &a in &t.agents {
            covered[a] = true;
        }
        terms.push(t);
    }
    let uncovered = (0..n).filter(|&v| !covered[v]).collect();
    Ok((terms, uncovered))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit square with both diagonals (K4) and a fifth point joined to two corners.
    fn square() -> (DMatrix<f64>, Vec<(usize, usize)>) {
        let p = DMatrix::from_row_slice(5, 2, &[0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0, 2.0, 0.5]);
        let edges = vec![
            (0, 1),
            (0, 2),
            (0, 3),
            (1, 2),
            (1, 3),
            (2, 3),
            (1, 4),
            (2, 4),
        ];
        (p, edges)
    }

    #[test]
    fn finds_the_four_clique_and_its_dependency() {
        let (p, edges) = square();
        let adj = adjacency(5, &edges);
        let found = cliques(&adj, 2, 100).unwrap();
        assert_eq!(found, vec![vec![0, 1, 2, 3]]);
        let term = clique_term(&p, &adj, &found[0]).unwrap().unwrap();
        // The square's dependency: p0 − p1 + p2 − p3 = 0, so b ∝ (1, −1, 1, −1).
        for (x, &bx) in term.b.iter().enumerate() {
            assert!((bx.abs() - 0.5).abs() < 1e-12, "{:?}", term.b);
            let same_sign_as_b0 = bx * term.b[0] > 0.0;
            assert_eq!(same_sign_as_b0, x % 2 == 0, "{:?}", term.b);
        }
        // Equilibrium: Σ_j w_ij (p_i − p_j) = 0 at every agent, from the edge entries.
        let mut force = [[0.0f64; 2]; 5];
        for &(e, w) in &term.entries {
            let (i, j) = edges[e];
            for c in 0..2 {
                force[i][c] += w * (p[(i, c)] - p[(j, c)]);
                force[j][c] += w * (p[(j, c)] - p[(i, c)]);
            }
        }
        assert!(force.iter().flatten().all(|f| f.abs() < 1e-12), "{force:?}");
        let (_, uncovered) = clique_terms(&p, &adj, 100).unwrap();
        assert_eq!(uncovered, vec![4]);
    }

    #[test]
    fn collinear_cliques_give_no_term_and_the_cap_stops() {
        let p = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 1.0, 0.0, 2.0, 0.0, 3.0, 0.0]);
        let edges = vec![(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
        let adj = adjacency(4, &edges);
        let found = cliques(&adj, 2, 100).unwrap();
        assert_eq!(found.len(), 1);
        assert!(clique_term(&p, &adj, &found[0]).unwrap().is_none());
        assert!(cliques(&adjacency(6, &complete(6)), 2, 3).is_none());
        assert_eq!(
            cliques(&adjacency(6, &complete(6)), 2, 100).unwrap().len(),
            15
        );
    }

    #[test]
    fn the_closed_form_dependency_is_the_svd_one_and_near_collinear_goes_to_the_svd() {
        let mut seed = 7u64;
        let mut next = || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let clique = [0, 1, 2, 3];
        for _ in 0..500 {
            // A small clique away from the origin, as in a large formation.
            let (cx, cy) = (next() * 3.0, next() * 3.0);
            let pc = DMatrix::from_fn(4, 2, |_, c| if c == 0 { cx } else { cy } + 0.02 * next());
            let closed = planar_dependency(&pc, &clique).expect("clearly planar");
            let svd = svd_dependency(&pc, &clique).unwrap().unwrap();
            let sign = closed
                .iter()
                .zip(&svd)
                .map(|(a, b)| a * b)
                .sum::<f64>()
                .signum();
            let diff = closed
                .iter()
                .zip(&svd)
                .fold(0.0_f64, |m, (a, b)| m.max((a - sign * b).abs()));
            assert!(diff < 1e-10, "{closed:?} vs {svd:?}");
        }
        // Collinear up to 10⁻¹³: not decided in closed form, and no term from the SVD.
        let pc = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 1.0, 1e-13, 2.0, 0.0, 3.0, 0.0]);
        assert!(planar_dependency(&pc, &clique).is_none());
        assert!(svd_dependency(&pc, &clique).unwrap().is_none());
    }

    fn complete(n: usize) -> Vec<(usize, usize)> {
        (0..n)
            .flat_map(|i| ((i + 1)..n).map(move |j| (i, j)))
            .collect()
    }
}
