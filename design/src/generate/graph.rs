//! Graph rules of the generator: which agents talk to which.
//!
//! Why this exists: the stress of Assumption 2 lives on the edges, so the graph decides
//! whether a formation can be controlled at all. A follower needs at least dim + 1
//! neighbours (with fewer, the equilibrium Σⱼ wᵢⱼ(aᵢ − aⱼ) = 0 forces its weights to
//! zero and Ω_ff is singular), and the graph must be connected. The rules here are
//! plain geometry on the nominal positions, deterministic for a given input; edges are
//! 0-based `(i, j)` with i < j, sorted, without duplicates or self-loops.

use std::collections::BTreeSet;

use nalgebra::DMatrix;

use super::error::GenerateError;

/// How the communication graph is built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraphRule {
    /// The Delaunay triangulation of the nominal positions (2-D only) plus, for every
    /// two triangles sharing an edge, the diagonal joining their far corners: about 5n
    /// edges. The plain triangulation admitted no PSD stress of rank n − 3 in any of our
    /// trials (n = 16…60); with the diagonals every trial did.
    Delaunay,
    /// The Delaunay triangulation alone (planar, at most 3n − 6 edges), plus, for any
    /// follower left with fewer than dim + 1 neighbours (an "ear" on the convex hull),
    /// edges to its nearest other agents. Usually fails Assumption 2 (see `Delaunay`).
    DelaunayPlain,
    /// Each agent joined to its k nearest agents, symmetrized (i ~ j if either is among
    /// the other's k nearest), then the components joined by their closest pairs.
    Knn { k: usize },
    /// The stacked triangulation of `design::stress::stacked_formation`: its own
    /// positions, leaders at the corners of an enclosing simplex, a PSD stress by
    /// construction.
    Stacked,
}

impl GraphRule {
    pub fn name(self) -> &'static str {
        match self {
            GraphRule::Delaunay => "delaunay",
            GraphRule::DelaunayPlain => "delaunay-plain",
            GraphRule::Knn { .. } => "knn",
            GraphRule::Stacked => "stacked",
        }
    }
}

fn dist2(p: &DMatrix<f64>, i: usize, j: usize) -> f64 {
    (0..p.ncols())
        .map(|a| (p[(i, a)] - p[(j, a)]).powi(2))
        .sum()
}

fn normalized(edges: impl IntoIterator<Item = (usize, usize)>) -> Vec<(usize, usize)> {
    let set: BTreeSet<(usize, usize)> = edges
        .into_iter()
        .filter(|(i, j)| i != j)
        .map(|(i, j)| (i.min(j), i.max(j)))
        .collect();
    set.into_iter().collect()
}

fn triangulate(positions: &DMatrix<f64>) -> Result<delaunator::Triangulation, GenerateError> {
    if positions.ncols() != 2 {
        return Err(GenerateError::DelaunayPlanarOnly {
            dim: positions.ncols(),
        });
    }
    let points: Vec<delaunator::Point> = (0..positions.nrows())
        .map(|i| delaunator::Point {
            x: positions[(i, 0)],
            y: positions[(i, 1)],
        })
        .collect();
    let t = delaunator::triangulate(&points);
    if t.triangles.is_empty() {
        return Err(GenerateError::Degenerate {
            reason: "the Delaunay triangulation is empty (all points on a line?)".into(),
        });
    }
    Ok(t)
}

fn triangle_edges(t: &delaunator::Triangulation) -> impl Iterator<Item = (usize, usize)> + '_ {
    t.triangles
        .chunks_exact(3)
        .flat_map(|tri| [(tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])])
}

/// The Delaunay triangulation's edges of 2-D points (`positions` is n×2).
pub fn delaunay_edges(positions: &DMatrix<f64>) -> Result<Vec<(usize, usize)>, GenerateError> {
    let t = triangulate(positions)?;
    Ok(normalized(triangle_edges(&t)))
}

/// The Delaunay edges plus, for every interior edge, the diagonal joining the far
/// corners of its two triangles.
pub fn delaunay_with_diagonals(
    positions: &DMatrix<f64>,
) -> Result<Vec<(usize, usize)>, GenerateError> {
    let t = triangulate(positions)?;
    let diagonals = (0..t.halfedges.len()).filter_map(|h| {
        let twin = t.halfedges[h];
        (twin != delaunator::EMPTY && h < twin).then(|| {
            (
                t.triangles[delaunator::prev_halfedge(h)],
                t.triangles[delaunator::prev_halfedge(twin)],
            )
        })
    });
    Ok(normalized(triangle_edges(&t).chain(diagonals)))
}

/// Indices of all agents sorted by distance from agent i (i itself excluded; ties by index).
fn by_distance(positions: &DMatrix<f64>, i: usize) -> Vec<usize> {
    let mut others: Vec<(f64, usize)> = (0..positions.nrows())
        .filter(|&j| j != i)
        .map(|j| (dist2(positions, i, j), j))
        .collect();
    others.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    others.into_iter().map(|(_, j)| j).collect()
}

/// The symmetrized k-nearest-neighbour graph (k < n); not necessarily connected.
pub fn knn_edges(positions: &DMatrix<f64>, k: usize) -> Vec<(usize, usize)> {
    let n = positions.nrows();
    normalized((0..n).flat_map(|i| {
        let mut near: Vec<(f64, usize)> = (0..n)
            .filter(|&j| j != i)
            .map(|j| (dist2(positions, i, j), j))
            .collect();
        let k = k.min(near.len());
        if k > 0 && k < near.len() {
            near.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        }
        near.truncate(k);
        near.into_iter().map(move |(_, j)| (i, j))
    }))
}

/// Degree of every agent.
pub fn degrees(n: usize, edges: &[(usize, usize)]) -> Vec<usize> {
    let mut deg = vec![0; n];
    for &(i, j) in edges {
        deg[i] += 1;
        deg[j] += 1;
    }
    deg
}

/// Connected component of every agent (labels 0.., in order of the smallest member).
pub fn components(n: usize, edges: &[(usize, usize)]) -> Vec<usize> {
    let mut adj = vec![Vec::new(); n];
    for &(i, j) in edges {
        adj[i].push(j);
        adj[j].push(i);
    }
    let mut label = vec![usize::MAX; n];
    let mut next = 0;
    for start in 0..n {
        if label[start] != usize::MAX {
            continue;
        }
        let mut stack = vec![start];
        label[start] = next;
        while let Some(v) = stack.pop() {
            for &w in &adj[v] {
                if label[w] == usize::MAX {
                    label[w] = next;
                    stack.push(w);
                }
            }
        }
        next += 1;
    }
    label
}

pub fn is_connected(n: usize, edges: &[(usize, usize)]) -> bool {
    components(n, edges).iter().all(|&c| c == 0)
}

/// Joins the components: while there are several, adds the shortest edge between the
/// component of agent 0 and the rest.
pub fn connect(positions: &DMatrix<f64>, edges: &mut Vec<(usize, usize)>) {
    let n = positions.nrows();
    loop {
        let label = components(n, edges);
        if label.iter().all(|&c| c == 0) {
            return;
        }
        let mut best = (f64::INFINITY, 0, 0);
        for i in (0..n).filter(|&i| label[i] == 0) {
            for j in (0..n).filter(|&j| label[j] != 0) {
                let d = dist2(positions, i, j);
                if d < best.0 {
                    best = (d, i, j);
                }
            }
        }
        edges.push((best.1.min(best.2), best.1.max(best.2)));
        *edges = normalized(edges.drain(..));
    }
}

/// Gives every agent in `agents` at least `min` neighbours (when n > min) by joining it
/// to its nearest non-neighbours.
pub fn ensure_min_degree(
    positions: &DMatrix<f64>,
    edges: &mut Vec<(usize, usize)>,
    agents: std::ops::Range<usize>,
    min: usize,
) {
    let n = positions.nrows();
    let mut deg = degrees(n, edges);
    let mut set: BTreeSet<(usize, usize)> = edges.iter().copied().collect();
    for i in agents {
        if deg[i] >= min {
            continue;
        }
        for j in by_distance(positions, i) {
            if deg[i] >= min {
                break;
            }
            if set.insert((i.min(j), i.max(j))) {
                deg[i] += 1;
                deg[j] += 1;
            }
        }
    }
    *edges = set.into_iter().collect();
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_points(n: usize, dim: usize, seed: u64) -> DMatrix<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        DMatrix::from_fn(n, dim, |_, _| rng.gen_range(-1.0..1.0))
    }

    fn segments_cross(p: &DMatrix<f64>, (a, b): (usize, usize), (c, d): (usize, usize)) -> bool {
        if a == c || a == d || b == c || b == d {
            return false;
        }
        let orient = |i: usize, j: usize, k: usize| {
            (p[(j, 0)] - p[(i, 0)]) * (p[(k, 1)] - p[(i, 1)])
                - (p[(j, 1)] - p[(i, 1)]) * (p[(k, 0)] - p[(i, 0)])
        };
        orient(a, b, c) * orient(a, b, d) < 0.0 && orient(c, d, a) * orient(c, d, b) < 0.0
    }

    #[test]
    fn delaunay_is_planar_sparse_and_connected() {
        for (n, seed) in [(10, 1), (60, 2), (200, 3)] {
            let p = random_points(n, 2, seed);
            let e = delaunay_edges(&p).unwrap();
            assert!(e.len() <= 3 * n - 6, "{} edges for {n} points", e.len());
            assert!(e.len() >= 2 * n - 3);
            assert!(is_connected(n, &e));
            assert!(e.iter().all(|&(i, j)| i < j && j < n));
            assert!(e.windows(2).all(|w| w[0] < w[1]), "sorted, no duplicates");
            for (x, &a) in e.iter().enumerate() {
                for &b in &e[x + 1..] {
                    assert!(!segments_cross(&p, a, b), "{a:?} crosses {b:?}");
                }
            }
        }
    }

    #[test]
    fn diagonals_add_one_edge_per_interior_edge() {
        let n = 200;
        let p = random_points(n, 2, 5);
        let plain = delaunay_edges(&p).unwrap();
        let more = delaunay_with_diagonals(&p).unwrap();
        assert!(plain.iter().all(|e| more.binary_search(e).is_ok()));
        assert!(
            more.len() > plain.len() + n && more.len() < 6 * n,
            "{}",
            more.len()
        );
        assert!(more.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn delaunay_refuses_3d_and_lines() {
        let p = random_points(10, 3, 1);
        assert!(matches!(
            delaunay_edges(&p),
            Err(GenerateError::DelaunayPlanarOnly { dim: 3 })
        ));
        let line = DMatrix::from_fn(5, 2, |i, a| if a == 0 { i as f64 } else { 0.0 });
        assert!(matches!(
            delaunay_edges(&line),
            Err(GenerateError::Degenerate { .. })
        ));
    }

    #[test]
    fn knn_is_symmetric_with_min_degree_k_and_connect_joins() {
        for dim in [2, 3] {
            let n = 150;
            let p = random_points(n, dim, 9);
            for k in [dim + 1, 6] {
                let mut e = knn_edges(&p, k);
                connect(&p, &mut e);
                assert!(degrees(n, &e).iter().all(|&d| d >= k));
                assert!(is_connected(n, &e));
                assert!(e.iter().all(|&(i, j)| i < j));
                assert!(e.windows(2).all(|w| w[0] < w[1]));
            }
        }
        // Two far-apart clusters: knn alone is disconnected, `connect` joins them.
        let p = DMatrix::from_fn(20, 2, |i, a| {
            let base = if i < 10 { 0.0 } else { 100.0 };
            base + ((i * 7 + a * 3) % 11) as f64 * 0.1 + a as f64 * (i % 3) as f64 * 0.05
        });
        let mut e = knn_edges(&p, 3);
        assert!(!is_connected(20, &e));
        connect(&p, &mut e);
        assert!(is_connected(20, &e));
    }

    #[test]
    fn min_degree_is_topped_up() {
        let p = random_points(30, 2, 4);
        let mut e = vec![(0, 1)];
        ensure_min_degree(&p, &mut e, 0..30, 3);
        assert!(degrees(30, &e).iter().all(|&d| d >= 3));
    }
}
