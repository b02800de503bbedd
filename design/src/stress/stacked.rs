//! Stacked triangulations (`stacked_formation`): generic positions in general
//! position, joined so that every agent lies in a (d+2)-clique, which gives them a
//! known valid stress. `coordinator generate --graph stacked` builds its graph this
//! way, and the tests and benchmarks use them as formations of any size.

use nalgebra::DMatrix;

/// Tiny deterministic 64-bit LCG (Knuth's MMIX constants) for [`stacked_formation`].
struct Lcg(u64);

impl Lcg {
    fn new(seed: u64) -> Self {
        let mut lcg = Lcg(seed ^ 0x9E37_79B9_7F4A_7C15);
        lcg.next_f64();
        lcg
    }

    /// Uniform in [0, 1).
    fn next_f64(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Barycentric coordinates of `p` in the simplex with vertex rows `simplex` of `positions`.
fn barycentric(positions: &DMatrix<f64>, simplex: &[usize], p: &[f64]) -> Option<Vec<f64>> {
    let dp = p.len();
    let a0 = simplex[0];
    let t = DMatrix::from_fn(dp, dp, |row, col| {
        positions[(simplex[col + 1], row)] - positions[(a0, row)]
    });
    let rhs = nalgebra::DVector::from_fn(dp, |row, _| p[row] - positions[(a0, row)]);
    let beta = t.lu().solve(&rhs)?;
    let mut coords = vec![1.0 - beta.sum()];
    coords.extend(beta.iter().copied());
    coords.iter().all(|v| v.is_finite()).then_some(coords)
}

/// A generic n-agent nominal formation in R^dp and a sparse graph on it, for tests and
/// benchmarks (e.g. the 100-agent benchmark). Deterministic in `seed` (inline LCG).
///
/// Agents 0..=dp are the vertices of the corner simplex {x ≥ −2, Σ(x_a + 2) ≤ 3dp + 1} and
/// form a clique; every later agent v gets a pseudo-random position in [−1, 1]^dp, lies in
/// one simplex of the current stacked triangulation, is joined to its dp + 1 vertices, and
/// splits it into dp + 1 simplices. So |E| = dp(dp+1)/2 + (n − dp − 1)(dp + 1) (294 edges
/// for n = 100, dp = 2; 390 for dp = 3), every agent has ≈ 2(dp + 1) neighbours, and with
/// the first dp + 1 agents as leaders the graph admits a PSD stress of rank n − dp − 1 with
/// Ω_ff ≻ 0: writing p_v = Σ α_va p_a over its simplex, b_v = e_v − Σ α_va e_a satisfies
/// b_vᵀ[P 1] = 0 and b_v b_vᵀ is supported on v's clique, so Ω = Σ_v b_v b_vᵀ is such a
/// stress (Ω_ff = B_fᵀ B_f with B_f unit triangular). Edges are returned as (i, j), i < j.
/// For n ≤ dp + 1 only (part of) the simplex clique is returned; for dp = 0 nothing.
pub fn stacked_formation(n: usize, dp: usize, seed: u64) -> (DMatrix<f64>, Vec<(usize, usize)>) {
    let mut positions = DMatrix::zeros(n, dp);
    let mut edges = Vec::new();
    if dp == 0 {
        return (positions, edges);
    }
    let corners = n.min(dp + 1);
    let side = 3.0 * dp as f64 + 1.0;
    for i in 0..corners {
        for a in 0..dp {
            positions[(i, a)] = if i == a + 1 { side - 2.0 } else { -2.0 };
        }
    }
    for i in 0..corners {
        for j in (i + 1)..corners {
            edges.push((i, j));
        }
    }
    let mut simplices: Vec<Vec<usize>> = vec![(0..=dp).collect()];
    let mut rng = Lcg::new(seed);
    for v in (dp + 1)..n {
        let p: Vec<f64> = (0..dp).map(|_| 2.0 * rng.next_f64() - 1.0).collect();
        for (a, &x) in p.iter().enumerate() {
            positions[(v, a)] = x;
        }
        // The simplex containing p: the one with the largest smallest barycentric coordinate.
        let mut best = (0, f64::NEG_INFINITY);
        for (s, simplex) in simplices.iter().enumerate() {
            if let Some(coords) = barycentric(&positions, simplex, &p) {
                let worst = coords.iter().fold(f64::INFINITY, |a, &b| a.min(b));
                if worst > best.1 {
                    best = (s, worst);
                }
            }
        }
        let chosen = simplices[best.0].clone();
        for &a in &chosen {
            edges.push((a, v));
        }
        for slot in 0..chosen.len() {
            let mut split = chosen.clone();
            split[slot] = v;
            if slot == 0 {
                simplices[best.0] = split;
            } else {
                simplices.push(split);
            }
        }
    }
    (positions, edges)
}
