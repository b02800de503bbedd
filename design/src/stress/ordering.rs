//! Fill-reducing orderings for the sparse Cholesky factors of `sparse.rs`: reverse
//! Cuthill–McKee for small matrices and graph nested dissection for large ones.
//!
//! Why this exists: the stress checks and the conditioning factor Ω_ff, Ω + σI and the
//! like dozens of times. Under reverse Cuthill–McKee the factor of a planar formation of
//! n agents is a band of width ~√n, so n^1.5 entries and n² work: at n = 10,000 the
//! factorizations and triangular solves were two thirds of `coordinator design`'s time
//! (`perf record -g`, issue 21.5). Nested dissection (George 1973; George & Liu 1981,
//! "automatic nested dissection") orders a separator after the two halves it splits,
//! recursively, which for planar graphs gives O(n log n) entries and O(n^1.5) work.
//!
//! The separators come from level structures: a pseudo-peripheral vertex of the part
//! (repeated breadth-first searches from the farthest vertex found), its BFS levels, and
//! the level whose separator is smallest for the balance it gives (|S|/(|near|·|far|),
//! each side at least a fifth of the part; the first level past half of the part had
//! 1.4–2.4× the flops in the factors at 10,000 agents); of that level only the vertices
//! with a neighbour in the next level are kept (the others join the near half). Parts of
//! at most [`LEAF`] vertices are ordered by reverse Cuthill–McKee. Deterministic: no
//! hashing, ties broken by index.

/// Parts this small are not dissected further.
const LEAF: usize = 64;

/// Reverse Cuthill–McKee order (`order[new] = old`) of the whole graph.
pub(super) fn rcm(adj: &[Vec<usize>]) -> Vec<usize> {
    let all: Vec<usize> = (0..adj.len()).collect();
    let mut mark = vec![0u32; adj.len()];
    let mut order = Vec::with_capacity(adj.len());
    rcm_part(adj, &all, &mut mark, 1, &mut order);
    order
}

/// Reverse Cuthill–McKee of the part `nodes` (marked `tag` in `mark`), appended to `out`.
fn rcm_part(adj: &[Vec<usize>], nodes: &[usize], mark: &mut [u32], tag: u32, out: &mut Vec<usize>) {
    for &v in nodes {
        mark[v] = tag;
    }
    let degree = |v: usize, mark: &[u32]| adj[v].iter().filter(|&&u| mark[u] == tag).count();
    let mut by_degree: Vec<(usize, usize)> = nodes.iter().map(|&v| (degree(v, mark), v)).collect();
    by_degree.sort_unstable();
    let start = out.len();
    let seen = tag.wrapping_add(1);
    for &(_, root) in &by_degree {
        if mark[root] != tag {
            continue;
        }
        mark[root] = seen;
        let mut head = out.len();
        out.push(root);
        while head < out.len() {
            let v = out[head];
            head += 1;
            let mut next: Vec<(usize, usize)> = adj[v]
                .iter()
                .filter(|&&u| mark[u] == tag)
                .map(|&u| (degree(u, mark), u))
                .collect();
            next.sort_unstable();
            for (_, u) in next {
                if mark[u] == tag {
                    mark[u] = seen;
                    out.push(u);
                }
            }
        }
    }
    out[start..].reverse();
}

/// BFS levels of the part marked `tag` from `root`: the vertices in BFS order and where
/// each level starts (plus the end). Uses `level` as scratch (usize::MAX = unvisited).
fn levels(
    adj: &[Vec<usize>],
    root: usize,
    mark: &[u32],
    tag: u32,
    level: &mut [usize],
) -> (Vec<usize>, Vec<usize>) {
    let mut queue = vec![root];
    level[root] = 0;
    let mut head = 0;
    while head < queue.len() {
        let v = queue[head];
        head += 1;
        for &u in &adj[v] {
            if mark[u] == tag && level[u] == usize::MAX {
                level[u] = level[v] + 1;
                queue.push(u);
            }
        }
    }
    let mut starts = vec![0];
    for k in 1..queue.len() {
        if level[queue[k]] != level[queue[k - 1]] {
            starts.push(k);
        }
    }
    starts.push(queue.len());
    (queue, starts)
}

/// Nested-dissection order (`order[new] = old`) of the graph (see the module doc).
pub(super) fn nested_dissection(adj: &[Vec<usize>]) -> Vec<usize> {
    let n = adj.len();
    let mut mark = vec![0u32; n];
    let mut level = vec![usize::MAX; n];
    let mut order = Vec::with_capacity(n);
    let mut next_tag = 1u32;
    // Work list of parts; a part's separator is emitted after both halves, so parts are
    // processed depth-first with the separators stacked.
    enum Job {
        Part(Vec<usize>),
        Emit(Vec<usize>),
    }
    let mut jobs = vec![Job::Part((0..n).collect())];
    while let Some(job) = jobs.pop() {
        let nodes = match job {
            Job::Emit(sep) => {
                order.extend(sep);
                continue;
            }
            Job::Part(nodes) => nodes,
        };
        next_tag = next_tag.wrapping_add(2);
        let tag = next_tag;
        if nodes.len() <= LEAF {
            rcm_part(adj, &nodes, &mut mark, tag, &mut order);
            continue;
        }
        for &v in &nodes {
            mark[v] = tag;
        }
        // A pseudo-peripheral root: BFS from the farthest vertex until the depth stops
        // growing (at most a few rounds).
        let mut root = nodes[0];
        let (mut queue, mut starts) = levels(adj, root, &mark, tag, &mut level);
        for _ in 0..4 {
            for &v in &queue {
                level[v] = usize::MAX;
            }
            let last = queue[starts[starts.len() - 2]..]
                .iter()
                .copied()
                .min_by_key(|&v| (adj[v].len(), v))
                .unwrap_or(root);
            let (q2, s2) = levels(adj, last, &mark, tag, &mut level);
            let deeper = s2.len() > starts.len();
            if deeper {
                root = last;
                queue = q2;
                starts = s2;
            } else {
                for &v in &q2 {
                    level[v] = usize::MAX;
                }
                let (q3, s3) = levels(adj, root, &mark, tag, &mut level);
                queue = q3;
                starts = s3;
                break;
            }
        }
        if queue.len() < nodes.len() {
            // Disconnected: the component of the root is one part, the rest another.
            let rest: Vec<usize> = nodes
                .iter()
                .copied()
                .filter(|&v| level[v] == usize::MAX)
                .collect();
            for &v in &queue {
                level[v] = usize::MAX;
            }
            jobs.push(Job::Part(rest));
            jobs.push(Job::Part(queue));
            continue;
        }
        let depth = starts.len() - 1;
        if depth < 3 {
            for &v in &queue {
                level[v] = usize::MAX;
            }
            rcm_part(adj, &nodes, &mut mark, tag, &mut order);
            continue;
        }
        // The separating level: of the levels that leave at least a fifth of the part
        // on either side (a third for the whole graph, whose two halves the factor
        // computes on two cores, `halves.rs`), the one whose separator (its vertices with a neighbour in
        // the next level) is smallest for the balance it gives, i.e. with the smallest
        // |S|/(|near|·|far|); by default the first whose end passes half of the part.
        let mut cut = vec![0usize; depth];
        for &v in &queue {
            let l = level[v];
            if adj[v].iter().any(|&u| mark[u] == tag && level[u] == l + 1) {
                cut[l] += 1;
            }
        }
        let total = queue.len();
        let half = total / 2;
        let share = if total == n { 3 } else { 5 };
        let m = (1..depth - 1)
            .filter_map(|k| {
                let far = total - starts[k + 1];
                let near = total - far - cut[k];
                (share * near.min(far) >= total)
                    .then(|| (k, cut[k] as f64 / (near as f64 * far as f64)))
            })
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .map(|(k, _)| k)
            .or_else(|| (1..depth - 1).find(|&k| starts[k + 1] > half))
            .unwrap_or(depth / 2);
        let mut near: Vec<usize> = queue[..starts[m]].to_vec();
        let far: Vec<usize> = queue[starts[m + 1]..].to_vec();
        let mut sep = Vec::new();
        for &v in &queue[starts[m]..starts[m + 1]] {
            if adj[v].iter().any(|&u| mark[u] == tag && level[u] == m + 1) {
                sep.push(v);
            } else {
                near.push(v);
            }
        }
        for &v in &queue {
            level[v] = usize::MAX;
        }
        jobs.push(Job::Emit(sep));
        jobs.push(Job::Part(far));
        jobs.push(Job::Part(near));
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(k: usize) -> Vec<Vec<usize>> {
        let mut adj = vec![Vec::new(); k * k];
        for y in 0..k {
            for x in 0..k {
                let v = y * k + x;
                if x + 1 < k {
                    adj[v].push(v + 1);
                    adj[v + 1].push(v);
                }
                if y + 1 < k {
                    adj[v].push(v + k);
                    adj[v + k].push(v);
                }
            }
        }
        adj
    }

    fn is_permutation(order: &[usize], n: usize) -> bool {
        let mut seen = vec![false; n];
        order.len() == n
            && order
                .iter()
                .all(|&v| !std::mem::replace(&mut seen[v], true))
    }

    /// Entries of the Cholesky factor of the pattern in this order (symbolic, by the
    /// elimination tree's row counts computed naively on small graphs).
    fn fill(adj: &[Vec<usize>], order: &[usize]) -> usize {
        let n = adj.len();
        let mut pos = vec![0; n];
        for (k, &v) in order.iter().enumerate() {
            pos[v] = k;
        }
        let mut sets: Vec<std::collections::BTreeSet<usize>> = (0..n)
            .map(|k| {
                adj[order[k]]
                    .iter()
                    .map(|&u| pos[u])
                    .filter(|&j| j > k)
                    .collect()
            })
            .collect();
        let mut total = 0;
        for k in 0..n {
            let s = std::mem::take(&mut sets[k]);
            total += s.len() + 1;
            if let Some(&parent) = s.iter().next() {
                let rest: Vec<usize> = s.iter().copied().filter(|&j| j != parent).collect();
                sets[parent].extend(rest);
            }
        }
        total
    }

    #[test]
    fn orders_are_permutations_and_dissection_fills_less_on_a_grid() {
        let adj = grid(40);
        let nd = nested_dissection(&adj);
        let rcm = rcm(&adj);
        assert!(is_permutation(&nd, adj.len()) && is_permutation(&rcm, adj.len()));
        let (f_nd, f_rcm) = (fill(&adj, &nd), fill(&adj, &rcm));
        assert!(f_nd < f_rcm, "nested dissection {f_nd} vs RCM {f_rcm}");
        // Deterministic.
        assert_eq!(nd, nested_dissection(&adj));
    }

    #[test]
    fn disconnected_and_tiny_graphs() {
        let mut adj = grid(12);
        adj.extend(
            grid(12)
                .into_iter()
                .map(|l| l.into_iter().map(|u| u + 144).collect()),
        );
        adj.push(Vec::new());
        let nd = nested_dissection(&adj);
        assert!(is_permutation(&nd, adj.len()));
        assert_eq!(nested_dissection(&[]), Vec::<usize>::new());
        assert_eq!(nested_dissection(&[vec![]]), vec![0]);
    }
}
