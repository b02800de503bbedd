//! Two cores for the sparse Cholesky factor: its two independent halves, and `both`.
//!
//! Why this exists: at 10,000 agents the design is mostly factors of Ω_ff and triangular
//! solves with them (`perf record` on `coordinator design`, issue 21.5: 39 % of the CPU in
//! the solves, 17 % in the factors, one solve after another in Lanczos), on a machine
//! with two cores. Under nested dissection (`ordering.rs`) the rows of L fall into two
//! halves [0, a) and [a, b) that share no entry of L, followed by their separator
//! [b, n): a row of one half only reads columns of its own half. So the forward solve
//! runs the two halves' columns at once and then the separator's; the backward solve
//! runs the separator's columns and then the two halves at once; the up-looking factor
//! (`cholesky.rs`) computes the two halves' rows at once and then the separator's.
//!
//! Every entry is computed with the same operations in the same order as on one core,
//! so the results are the same to the bit: in the forward solve the far half's updates
//! of separator entries are recorded and applied after the near half's, which is the
//! order of the sequential loop. Deterministic; no unsafe code.

/// A split of the rows of L: [0, a) and [a, b) independent, [b, n) after both.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Halves {
    pub a: usize,
    pub b: usize,
    /// For every column j < b, the first entry of column j (after its diagonal) whose
    /// row is ≥ b (the column's rows are ascending).
    pub cut: Vec<usize>,
}

/// Factors with fewer entries than this are factored and solved on one core (a thread
/// costs ~30 µs; a solve with 10⁵ entries ~0.3 ms).
pub(super) const HALVES_FROM: usize = 100_000;

/// `a()` on this thread and `b()` on another, both results (a panic in either is
/// resumed here).
pub(super) fn both<A: Send, B: Send>(
    a: impl FnOnce() -> A + Send,
    b: impl FnOnce() -> B + Send,
) -> (A, B) {
    std::thread::scope(|scope| {
        let other = scope.spawn(b);
        let here = a();
        let there = other
            .join()
            .unwrap_or_else(|e| std::panic::resume_unwind(e));
        (here, there)
    })
}

/// The split of a factor with column starts `start` (diagonal first, rows ascending in
/// `rows`), row patterns `row_cols[row_start[k]..row_start[k + 1]]` and elimination tree
/// `parent`, or `None` if it has no two halves with a fifth of their entries each at
/// least that leave at least half of the entries outside the separator.
///
/// The separator is the chain at the top of the elimination tree (b..n with
/// parent[k] = k + 1, the last separator of nested dissection); `a` is the valid cut
/// (no row of [a, b) with a column below a) that splits the entries of the columns
/// below b most evenly.
pub(super) fn find(
    start: &[usize],
    rows: &[usize],
    row_start: &[usize],
    row_cols: &[usize],
    parent: &[usize],
) -> Option<Halves> {
    let n = parent.len();
    if n < 4 {
        return None;
    }
    let mut b = n - 1;
    while b > 0 && parent[b - 1] == b {
        b -= 1;
    }
    // The lowest column each row of [a, b) reaches, as a suffix minimum.
    let mut low = vec![0; b + 1];
    low[b] = usize::MAX;
    for k in (0..b).rev() {
        let row_min = row_cols[row_start[k]..row_start[k + 1]]
            .iter()
            .copied()
            .fold(k, usize::min);
        low[k] = low[k + 1].min(row_min);
    }
    let below = start[b];
    let best = (1..b)
        .filter(|&a| low[a] >= a)
        .min_by_key(|&a| start[a].abs_diff(below - start[a]))?;
    let a = best;
    let (near, far) = (start[a], below - start[a]);
    if 2 * below < start[n] || 5 * near.min(far) < below {
        return None;
    }
    let cut = (0..b)
        .map(|j| {
            let column = &rows[start[j] + 1..start[j + 1]];
            start[j] + 1 + column.partition_point(|&r| r < b)
        })
        .collect();
    Some(Halves { a, b, cut })
}

/// x ← L⁻¹ x and then x ← L⁻ᵀ x (L by columns, diagonal first) with the halves on two
/// cores: the same operations in the same order as the sequential solve.
pub(super) fn solve(h: &Halves, start: &[usize], rows: &[usize], values: &[f64], x: &mut [f64]) {
    let n = start.len() - 1;
    let (a, b) = (h.a, h.b);
    // Forward: columns [0, a) and [a, b) at once, then the separator's.
    let records: Vec<f64> = {
        let (near, rest) = x.split_at_mut(a);
        let (far, sep) = rest.split_at_mut(b - a);
        let ((), records) = both(
            || {
                for j in 0..a {
                    let xj = near[j] / values[start[j]];
                    near[j] = xj;
                    let cut = h.cut[j];
                    for p in (start[j] + 1)..cut {
                        near[rows[p]] -= values[p] * xj;
                    }
                    for p in cut..start[j + 1] {
                        sep[rows[p] - b] -= values[p] * xj;
                    }
                }
            },
            || {
                let mut records = Vec::new();
                for j in a..b {
                    let xj = far[j - a] / values[start[j]];
                    far[j - a] = xj;
                    let cut = h.cut[j];
                    for p in (start[j] + 1)..cut {
                        far[rows[p] - a] -= values[p] * xj;
                    }
                    records.extend((cut..start[j + 1]).map(|p| values[p] * xj));
                }
                records
            },
        );
        records
    };
    let mut q = 0;
    for j in a..b {
        for p in h.cut[j]..start[j + 1] {
            x[rows[p]] -= records[q];
            q += 1;
        }
    }
    for j in b..n {
        let xj = x[j] / values[start[j]];
        x[j] = xj;
        for p in (start[j] + 1)..start[j + 1] {
            x[rows[p]] -= values[p] * xj;
        }
    }
    // Backward: the separator's columns, then [0, a) and [a, b) at once.
    for j in (b..n).rev() {
        let mut xj = x[j];
        for p in (start[j] + 1)..start[j + 1] {
            xj -= values[p] * x[rows[p]];
        }
        x[j] = xj / values[start[j]];
    }
    let (near, rest) = x.split_at_mut(a);
    let (far, sep) = rest.split_at_mut(b - a);
    let sep: &[f64] = sep;
    both(
        || {
            for j in (0..a).rev() {
                let mut xj = near[j];
                let cut = h.cut[j];
                for p in (start[j] + 1)..cut {
                    xj -= values[p] * near[rows[p]];
                }
                for p in cut..start[j + 1] {
                    xj -= values[p] * sep[rows[p] - b];
                }
                near[j] = xj / values[start[j]];
            }
        },
        || {
            for j in (a..b).rev() {
                let mut xj = far[j - a];
                let cut = h.cut[j];
                for p in (start[j] + 1)..cut {
                    xj -= values[p] * far[rows[p] - a];
                }
                for p in cut..start[j + 1] {
                    xj -= values[p] * sep[rows[p] - b];
                }
                far[j - a] = xj / values[start[j]];
            }
        },
    );
}
