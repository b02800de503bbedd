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
//!
//! The symbolic part ([`Symbolic`]: elimination tree, row patterns, the structure of L)
//! is kept apart from the numeric one, so that the conditioning, which factors Ω_ff(c)
//! of one pattern for every trial c, analyses it once; and large factors are computed
//! and solved by their two independent halves on two cores (`halves.rs`), with the same
//! arithmetic as on one.

use std::ops::Range;
use std::sync::Arc;

use super::halves::{self, Halves};

/// The structure of L (by columns, the diagonal first, rows ascending) and its rows'
/// patterns, shared by every numeric factor of one pattern.
pub(super) struct Structure {
    n: usize,
    start: Vec<usize>,
    rows: Vec<usize>,
    /// Row k's off-diagonal columns, in the order `ereach` gives them (which is the
    /// order of the sequential factor's arithmetic).
    row_start: Vec<usize>,
    row_cols: Vec<usize>,
    halves: Option<Halves>,
}

/// L by columns: the diagonal first in each column, then the rows below ascending.
pub(super) struct Cholesky {
    structure: Arc<Structure>,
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

/// The symbolic factorization of a pattern: the elimination tree's row patterns and
/// the structure of L.
///
/// Why: the conditioning of `conditioned.rs` factors Ω_ff(c) for a dozen c with one
/// pattern; the elimination tree and the row patterns are the same every time.
pub(super) struct Symbolic {
    /// Entries of A (the upper triangle by columns) the pattern was analysed for.
    a_start: Vec<usize>,
    a_rows: Vec<usize>,
    structure: Arc<Structure>,
}

impl Symbolic {
    /// The elimination tree, the row patterns and the structure of L for A's pattern.
    pub fn analyse(a: &Upper) -> Symbolic {
        Self::analyse_from(a, halves::HALVES_FROM)
    }

    /// As [`Symbolic::analyse`], split in halves from `halves_from` entries of L.
    pub(super) fn analyse_from(a: &Upper, halves_from: usize) -> Symbolic {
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
        // Row patterns (in `ereach` order) and column counts.
        let mut mark = vec![NONE; n];
        let mut stack = vec![0; n];
        let mut count = vec![1usize; n];
        let mut row_start = Vec::with_capacity(n + 1);
        row_start.push(0);
        let mut row_cols = Vec::new();
        for k in 0..n {
            let top = ereach(a, k, &parent, &mut mark, &mut stack);
            for &i in &stack[top..n] {
                count[i] += 1;
            }
            row_cols.extend_from_slice(&stack[top..n]);
            row_start.push(row_cols.len());
        }
        let mut start = vec![0; n + 1];
        for k in 0..n {
            start[k + 1] = start[k] + count[k];
        }
        // The rows of every column, in the order the factor fills them.
        let mut rows = vec![0; start[n]];
        let mut next = start.clone();
        for k in 0..n {
            for &i in &row_cols[row_start[k]..row_start[k + 1]] {
                rows[next[i]] = k;
                next[i] += 1;
            }
            rows[next[k]] = k;
            next[k] += 1;
        }
        let halves = if start[n] >= halves_from {
            halves::find(&start, &rows, &row_start, &row_cols, &parent)
        } else {
            None
        };
        Symbolic {
            a_start: a.start.clone(),
            a_rows: a.rows.clone(),
            structure: Arc::new(Structure {
                n,
                start,
                rows,
                row_start,
                row_cols,
                halves,
            }),
        }
    }

    /// Whether `a` has exactly the pattern this was analysed for.
    pub fn fits(&self, a: &Upper) -> bool {
        a.n == self.structure.n && a.start == self.a_start && a.rows == self.a_rows
    }

    /// L with A = L Lᵀ for an A of the analysed pattern ([`Symbolic::fits`]), or
    /// `None` if A is not (numerically) positive definite.
    pub fn factor(&self, a: &Upper) -> Option<Cholesky> {
        debug_assert!(self.fits(a));
        let s = &*self.structure;
        let n = s.n;
        let mut values = vec![0.0; s.start[n]];
        let mut next = s.start[..n].to_vec();
        let mut x = vec![0.0; n];
        let done = match &s.halves {
            None => 0,
            Some(h) => {
                let (va, rest) = values.split_at_mut(s.start[h.a]);
                let vb = &mut rest[..s.start[h.b] - s.start[h.a]];
                let (na, rest) = next.split_at_mut(h.a);
                let nb = &mut rest[..h.b - h.a];
                let x = &mut x;
                let (near, far) = halves::both(
                    || rows_into(s, a, 0..h.a, 0, va, na, x),
                    || rows_into(s, a, h.a..h.b, h.a, vb, nb, &mut vec![0.0; n]),
                );
                if !(near && far) {
                    return None;
                }
                h.b
            }
        };
        if !rows_into(s, a, done..n, 0, &mut values, &mut next, &mut x) {
            return None;
        }
        Some(Cholesky {
            structure: self.structure.clone(),
            values,
        })
    }
}

/// Rows `ks` of L by the up-looking step (one sparse triangular solve per row), into
/// `values` and `next` that start at column `c0` (entry `start[c0]`); `x` is zero
/// scratch of length n, left zero. `false` if a pivot is not positive and finite.
fn rows_into(
    s: &Structure,
    a: &Upper,
    ks: Range<usize>,
    c0: usize,
    values: &mut [f64],
    next: &mut [usize],
    x: &mut [f64],
) -> bool {
    let base = s.start[c0];
    for k in ks {
        for p in a.start[k]..a.start[k + 1] {
            let i = a.rows[p];
            if i <= k {
                x[i] += a.values[p];
            }
        }
        let mut d = x[k];
        x[k] = 0.0;
        for &i in &s.row_cols[s.row_start[k]..s.row_start[k + 1]] {
            let first = s.start[i];
            let lki = x[i] / values[first - base];
            x[i] = 0.0;
            let end = next[i - c0];
            for p in (first + 1)..end {
                x[s.rows[p]] -= values[p - base] * lki;
            }
            d -= lki * lki;
            next[i - c0] = end + 1;
            values[end - base] = lki;
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let p = next[k - c0];
        next[k - c0] += 1;
        values[p - base] = d.sqrt();
    }
    true
}

impl Cholesky {
    /// L with A = L Lᵀ, or `None` if A is not (numerically) positive definite.
    #[cfg(test)]
    pub fn factor(a: &Upper) -> Option<Cholesky> {
        Symbolic::analyse(a).factor(a)
    }

    /// Entries of L.
    pub fn nnz(&self) -> usize {
        self.values.len()
    }

    /// x ← A⁻¹ x in place.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        let st = &*self.structure;
        let (s, r, v) = (&st.start, &st.rows, &self.values);
        if let Some(h) = &st.halves {
            return halves::solve(h, s, r, v, x);
        }
        for j in 0..st.n {
            let xj = x[j] / v[s[j]];
            x[j] = xj;
            for p in (s[j] + 1)..s[j + 1] {
                x[r[p]] -= v[p] * xj;
            }
        }
        for j in (0..st.n).rev() {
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

    #[test]
    fn the_halves_on_two_cores_give_the_sequential_factor_and_solve_to_the_bit() {
        // A 40×40 grid Laplacian plus a varying diagonal, in nested-dissection order.
        let k = 40;
        let n = k * k;
        let mut adj = vec![Vec::new(); n];
        let mut edges = Vec::new();
        for y in 0..k {
            for x in 0..k {
                let v = y * k + x;
                for u in [(x + 1 < k).then_some(v + 1), (y + 1 < k).then_some(v + k)]
                    .into_iter()
                    .flatten()
                {
                    adj[v].push(u);
                    adj[u].push(v);
                    edges.push((v, u));
                }
            }
        }
        let order = super::super::ordering::nested_dissection(&adj);
        let mut new_of = vec![0; n];
        for (new, &old) in order.iter().enumerate() {
            new_of[old] = new;
        }
        let off: Vec<(usize, usize, f64)> = edges
            .iter()
            .map(|&(i, j)| (new_of[i], new_of[j], -1.0 - 0.01 * (i % 7) as f64))
            .collect();
        let mut diag: Vec<f64> = (0..n).map(|i| 0.1 + 0.001 * (i % 13) as f64).collect();
        for &(i, j, v) in &off {
            diag[i] -= v;
            diag[j] -= v;
        }
        let upper = Upper::from_entries(&diag, &off);
        let one = Symbolic::analyse_from(&upper, usize::MAX);
        let two = Symbolic::analyse_from(&upper, 0);
        assert!(one.structure.halves.is_none());
        let h = two
            .structure
            .halves
            .as_ref()
            .expect("nested dissection has halves");
        assert!(0 < h.a && h.a < h.b && h.b < n, "{} {}", h.a, h.b);
        let (l1, l2) = (one.factor(&upper).unwrap(), two.factor(&upper).unwrap());
        let same = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
        };
        assert!(same(&l1.values, &l2.values));
        let b: Vec<f64> = (0..n).map(|i| (0.37 * i as f64).sin()).collect();
        let (mut x1, mut x2) = (b.clone(), b.clone());
        l1.solve_in_place(&mut x1);
        l2.solve_in_place(&mut x2);
        assert!(same(&x1, &x2));
        // And it is the solution: A x = b.
        let mut ax: Vec<f64> = (0..n).map(|i| diag[i] * x2[i]).collect();
        for &(i, j, v) in &off {
            ax[i] += v * x2[j];
            ax[j] += v * x2[i];
        }
        let residual = ax
            .iter()
            .zip(&b)
            .fold(0.0_f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(residual < 1e-12, "{residual}");
        // A pivot that fails in either half or in the separator fails the factor.
        for bad in [0, h.a, h.b] {
            let mut d = diag.clone();
            d[bad] = -1.0;
            assert!(
                two.factor(&Upper::from_entries(&d, &off)).is_none(),
                "{bad}"
            );
        }
    }
}
