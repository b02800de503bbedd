//! A sparse Cholesky factorization A = L Lᵀ (up-looking, as CSparse's `cs_chol`,
//! Davis 2006, "Direct Methods for Sparse Linear Systems", ch. 4) and its solves.
//!
//! Why this exists: `nalgebra_sparse`'s `CscCholesky` recomputes its symbolic pattern
//! with allocations on every call and its left-looking update walks whole columns, so at
//! n = 2,000 one factorization of Ω_ff took ~40 ms where its ~10⁶ flops need ~2 ms, and
//! the conditioned method factors Ω_ff once per iteration (`perf record -g` on `coordinator
//! design`, issue 21.5: factorizations and triangular solves were ~60 % of the time).
//! Here the row patterns of L come from the elimination tree (`ereach`), each row is one
//! sparse triangular solve, and the work is the flop count. The input is the matrix's
//! lower triangle by rows, which is its upper triangle by columns.

/// L by columns: the diagonal first in each column, then the rows below ascending.
pub(super) struct Cholesky {
    n: usize,
    start: Vec<usize>,
    rows: Vec<usize>,
    values: Vec<f64>,
}

/// The upper triangle of a symmetric matrix by columns: for column k the rows i ≤ k
/// (any order) and values.
pub(super) struct Upper {
    pub n: usize,
    pub start: Vec<usize>,
    pub rows: Vec<usize>,
    pub values: Vec<f64>,
}

impl Upper {
    /// From the diagonal and the off-diagonal entries (i, j, v), i ≠ j, any order.
    pub fn from_entries(diag: &[f64], off: &[(usize, usize, f64)]) -> Upper {
        let n = diag.len();
        let mut count = vec![1usize; n];
        for &(i, j, _) in off {
            count[i.max(j)] += 1;
        }
        let mut start = vec![0; n + 1];
        for k in 0..n {
            start[k + 1] = start[k] + count[k];
        }
        let mut at = start.clone();
        let mut rows = vec![0; start[n]];
        let mut values = vec![0.0; start[n]];
        for (k, &d) in diag.iter().enumerate() {
            rows[at[k]] = k;
            values[at[k]] = d;
            at[k] += 1;
        }
        for &(i, j, v) in off {
            let (r, c) = (i.min(j), i.max(j));
            rows[at[c]] = r;
            values[at[c]] = v;
            at[c] += 1;
        }
        Upper {
            n,
            start,
            rows,
            values,
        }
    }
}

const NONE: usize = usize::MAX;

/// The nonzero pattern of row k of L (without the diagonal) into `stack[top..]`, in an
/// order where every entry comes after the entries it depends on.
fn ereach(a: &Upper, k: usize, parent: &[usize], mark: &mut [usize], stack: &mut [usize]) -> usize {
    let n = a.n;
    let mut top = n;
    mark[k] = k;
    for p in a.start[k]..a.start[k + 1] {
        let mut i = a.rows[p];
        if i > k {
            continue;
        }
        let mut len = 0;
        while mark[i] != k {
            stack[len] = i;
            len += 1;
            mark[i] = k;
            i = parent[i];
            if i == NONE {
                break;
            }
        }
        while len > 0 {
            top -= 1;
            len -= 1;
            stack[top] = stack[len];
        }
    }
    top
}

impl Cholesky {
    /// L with A = L Lᵀ, or `None` if A is not (numerically) positive definite.
    pub fn factor(a: &Upper) -> Option<Cholesky> {
        let n = a.n;
        // Elimination tree (path compression through `ancestor`).
        let mut parent = vec![NONE; n];
        let mut ancestor = vec![NONE; n];
        for k in 0..n {
            for p in a.start[k]..a.start[k + 1] {
                let mut i = a.rows[p];
                while i != NONE && i < k {
                    let next = ancestor[i];
                    ancestor[i] = k;
                    if next == NONE {
                        parent[i] = k;
                    }
                    i = next;
                }
            }
        }
        // Column counts from the row patterns.
        let mut mark = vec![NONE; n];
        let mut stack = vec![0; n];
        let mut count = vec![1usize; n];
        for k in 0..n {
            let top = ereach(a, k, &parent, &mut mark, &mut stack);
            for &i in &stack[top..n] {
                count[i] += 1;
            }
        }
        let mut start = vec![0; n + 1];
        for k in 0..n {
            start[k + 1] = start[k] + count[k];
        }
        let nnz = start[n];
        let mut rows = vec![0; nnz];
        let mut values = vec![0.0; nnz];
        let mut next = start.clone();
        let mut x = vec![0.0; n];
        mark.fill(NONE);
        for k in 0..n {
            let top = ereach(a, k, &parent, &mut mark, &mut stack);
            for p in a.start[k]..a.start[k + 1] {
                let i = a.rows[p];
                if i <= k {
                    x[i] += a.values[p];
                }
            }
            let mut d = x[k];
            x[k] = 0.0;
            for &i in &stack[top..n] {
                let lki = x[i] / values[start[i]];
                x[i] = 0.0;
                for p in (start[i] + 1)..next[i] {
                    x[rows[p]] -= values[p] * lki;
                }
                d -= lki * lki;
                let p = next[i];
                next[i] += 1;
                rows[p] = k;
                values[p] = lki;
            }
            if !(d > 0.0 && d.is_finite()) {
                return None;
            }
            let p = next[k];
            next[k] += 1;
            rows[p] = k;
            values[p] = d.sqrt();
        }
        Some(Cholesky {
            n,
            start,
            rows,
            values,
        })
    }

    /// Entries of L.
    pub fn nnz(&self) -> usize {
        self.values.len()
    }

    /// x ← A⁻¹ x in place.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        let (s, r, v) = (&self.start, &self.rows, &self.values);
        for j in 0..self.n {
            let xj = x[j] / v[s[j]];
            x[j] = xj;
            for p in (s[j] + 1)..s[j + 1] {
                x[r[p]] -= v[p] * xj;
            }
        }
        for j in (0..self.n).rev() {
            let mut xj = x[j];
            for p in (s[j] + 1)..s[j + 1] {
                xj -= v[p] * x[r[p]];
            }
            x[j] = xj / v[s[j]];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn solves_a_sparse_spd_system_and_refuses_an_indefinite_one() {
        // A path Laplacian plus the identity, with one long edge.
        let n = 30;
        let mut off = Vec::new();
        for i in 0..n - 1 {
            off.push((i, i + 1, -1.0));
        }
        off.push((25, 3, -0.5));
        let mut diag = vec![1.0; n];
        for &(i, j, v) in &off {
            diag[i] -= v;
            diag[j] -= v;
        }
        let dense = DMatrix::from_fn(n, n, |r, c| {
            if r == c {
                diag[r]
            } else {
                off.iter()
                    .filter(|&&(i, j, _)| (i, j) == (r, c) || (j, i) == (r, c))
                    .map(|e| e.2)
                    .sum()
            }
        });
        let chol = Cholesky::factor(&Upper::from_entries(&diag, &off)).unwrap();
        let b = DVector::from_fn(n, |i, _| (i as f64).sin());
        let mut x = b.as_slice().to_vec();
        chol.solve_in_place(&mut x);
        let residual = (&dense * DVector::from_vec(x) - &b).amax();
        assert!(residual < 1e-12, "{residual}");
        diag[7] = -1.0;
        assert!(Cholesky::factor(&Upper::from_entries(&diag, &off)).is_none());
    }
}
