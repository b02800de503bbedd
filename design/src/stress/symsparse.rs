//! The symmetric sparse matrix of the stress checks ([`SymSparse`]) and its sparse
//! Cholesky factor with its fill-reducing order ([`Factor`]).
//!
//! Why apart from `sparse.rs`: both the checks (`sparse.rs`) and the anchored rank test
//! (`schur.rs`, which `sparse.rs` calls) need them; this leaf keeps the imports one way.

use nalgebra::{DMatrix, DVector};

use super::cholesky::{Cholesky, Symbolic, Upper};
use super::ordering;

/// Matrices with at least this many rows are ordered by nested dissection.
const DISSECT_FROM: usize = 200;

/// A symmetric sparse matrix: diagonal plus the upper off-diagonal entries (i < j).
pub(super) struct SymSparse {
    pub n: usize,
    pub diag: Vec<f64>,
    pub off: Vec<(usize, usize, f64)>,
}

impl SymSparse {
    /// Ω of the weights on the edges (i < j) with the given diagonal.
    pub fn stress(edges: &[(usize, usize)], weights: &[f64], diag: &[f64]) -> Self {
        let off = edges
            .iter()
            .zip(weights)
            .map(|(&(i, j), &w)| (i, j, -w))
            .collect();
        SymSparse {
            n: diag.len(),
            diag: diag.to_vec(),
            off,
        }
    }

    /// y = A x.
    pub fn apply(&self, x: &DVector<f64>) -> DVector<f64> {
        let mut y = DVector::from_fn(self.n, |i, _| self.diag[i] * x[i]);
        for &(i, j, v) in &self.off {
            y[i] += v * x[j];
            y[j] += v * x[i];
        }
        y
    }

    /// The principal submatrix on `rows` (ascending) and, for the other indices, the map.
    pub(super) fn principal(&self, rows: &[usize]) -> SymSparse {
        let mut at = vec![usize::MAX; self.n];
        for (k, &r) in rows.iter().enumerate() {
            at[r] = k;
        }
        let off = self
            .off
            .iter()
            .filter(|&&(i, j, _)| at[i] != usize::MAX && at[j] != usize::MAX)
            .map(|&(i, j, v)| (at[i], at[j], v))
            .collect();
        SymSparse {
            n: rows.len(),
            diag: rows.iter().map(|&r| self.diag[r]).collect(),
            off,
        }
    }

    /// The fill-reducing order (`order[new] = old`) of the pattern: reverse
    /// Cuthill–McKee up to [`DISSECT_FROM`] rows, nested dissection above
    /// (`ordering.rs`). Deterministic.
    fn fill_order(&self) -> Vec<usize> {
        let mut adj: Vec<Vec<usize>> = vec![Vec::new(); self.n];
        for &(i, j, v) in &self.off {
            if v != 0.0 {
                adj[i].push(j);
                adj[j].push(i);
            }
        }
        for list in &mut adj {
            list.sort_unstable();
            list.dedup();
        }
        if self.n < DISSECT_FROM {
            ordering::rcm(&adj)
        } else {
            ordering::nested_dissection(&adj)
        }
    }

    /// Cholesky factor of A + shift·I in a fill-reducing order (`cholesky.rs`); `None`
    /// if not positive definite.
    pub(super) fn cholesky(&self, shift: f64) -> Option<Factor> {
        let (analysis, upper) = self.analysed(shift);
        let chol = analysis.symbolic.factor(&upper)?;
        Some(Factor {
            chol,
            order: analysis.order,
        })
    }

    /// The fill-reducing order and the symbolic factor of this matrix's pattern, for
    /// factors of matrices with the same pattern ([`Analysis::factor`]).
    pub(super) fn analyse(&self) -> Analysis {
        self.analysed(0.0).0
    }

    /// The analysis and the permuted upper triangle of A + shift·I.
    fn analysed(&self, shift: f64) -> (Analysis, Upper) {
        let order = self.fill_order();
        let mut new_of = vec![0; self.n];
        for (new, &old) in order.iter().enumerate() {
            new_of[old] = new;
        }
        let upper = self.permuted(&order, &new_of, shift);
        let analysis = Analysis {
            symbolic: Symbolic::analyse(&upper),
            order,
            new_of,
            pattern: self.off.iter().map(|&(i, j, v)| (i, j, v != 0.0)).collect(),
        };
        (analysis, upper)
    }

    /// The upper triangle of P (A + shift·I) Pᵀ by columns, for `order[new] = old`.
    fn permuted(&self, order: &[usize], new_of: &[usize], shift: f64) -> Upper {
        let diag: Vec<f64> = order.iter().map(|&old| self.diag[old] + shift).collect();
        let off: Vec<(usize, usize, f64)> = self
            .off
            .iter()
            .map(|&(i, j, v)| (new_of[i], new_of[j], v))
            .collect();
        Upper::from_entries(&diag, &off)
    }
}

/// A fill-reducing order and symbolic factorization, computed once for a pattern.
///
/// Why: the conditioning factors Ω_ff(c) for every trial c, always the same pattern;
/// the order (nested dissection), the elimination tree and the row patterns need
/// computing once (the dissection's searches alone were 3 % of the design's CPU at
/// 10,000 agents, `perf`).
pub(super) struct Analysis {
    order: Vec<usize>,
    new_of: Vec<usize>,
    symbolic: Symbolic,
    /// The off-diagonal entries analysed, and which were nonzero: the order depends on
    /// the nonzeros (`fill_order`), so another zero set is analysed afresh.
    pattern: Vec<(usize, usize, bool)>,
}

impl Analysis {
    /// The factor of A + shift·I, the same as `a.cholesky(shift)` (bit for bit: the same
    /// order, pattern and arithmetic); `a` is analysed afresh when its entries or their
    /// zeros differ from the analysed ones.
    pub(super) fn factor(&self, a: &SymSparse, shift: f64) -> Option<Factor> {
        let same = a.n == self.order.len()
            && a.off.len() == self.pattern.len()
            && a.off
                .iter()
                .zip(&self.pattern)
                .all(|(&(i, j, v), &(pi, pj, nz))| i == pi && j == pj && (v != 0.0) == nz);
        if !same {
            return a.cholesky(shift);
        }
        let upper = a.permuted(&self.order, &self.new_of, shift);
        let chol = self.symbolic.factor(&upper)?;
        Some(Factor {
            chol,
            order: self.order.clone(),
        })
    }
}

/// A sparse Cholesky factor with its ordering.
pub(super) struct Factor {
    chol: Cholesky,
    order: Vec<usize>,
}

impl Factor {
    /// X = A⁻¹ B for the n×k matrix B.
    pub(super) fn solve(&self, b: &DMatrix<f64>) -> DMatrix<f64> {
        let mut out = DMatrix::zeros(b.nrows(), b.ncols());
        let mut x = vec![0.0; b.nrows()];
        for c in 0..b.ncols() {
            for (new, &old) in self.order.iter().enumerate() {
                x[new] = b[(old, c)];
            }
            self.chol.solve_in_place(&mut x);
            for (new, &old) in self.order.iter().enumerate() {
                out[(old, c)] = x[new];
            }
        }
        out
    }

    pub(super) fn solve_vec(&self, b: &DVector<f64>) -> DVector<f64> {
        let mut x: Vec<f64> = self.order.iter().map(|&old| b[old]).collect();
        self.chol.solve_in_place(&mut x);
        let mut out = DVector::zeros(b.len());
        for (new, &old) in self.order.iter().enumerate() {
            out[old] = x[new];
        }
        out
    }

    /// Entries of the factor L.
    #[allow(dead_code)]
    pub(super) fn nnz(&self) -> usize {
        self.chol.nnz()
    }
}
