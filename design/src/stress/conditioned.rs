//! The conditioned stress for large swarms: local PSD stresses, weighted against each
//! other so that Ω_ff is as well conditioned as a first-order method can make it.
//!
//! Why this exists: what the followers' convergence needs is not a large λ_min(Ω) under
//! some normalization but a large ratio λ_min(Ω_ff)/λ_max(Ω_ff). The slowest follower mode
//! of the compensation estimator θ̇_f = −(Ω_ff D ⊗ I)θ_f (9) decays at s·d·λ_min(Ω_ff) for a
//! stress scaled by s, while its forward-Euler step at dt is stable only for
//! dt·s·λ_max(Ω_ff)·max dᵢ < 2 (`scale.rs`): once s is chosen at that limit, the rate that
//! remains is ∝ λ_min/λ_max. The local method (`local.rs`) sums neighbourhood stresses of
//! equal norm, which leaves the ratio wherever the geometry puts it (cond(Ω_ff) ≈ 140–200
//! with a tenth of the agents spread as leaders, measured at n = 300 and 1000).
//!
//! Here Ω(c) = Σₜ cₜ Ωₜ with cₜ > 0 over terms Ωₜ that are each a PSD equilibrium stress
//! (so every Ω(c) is one): the rank-1 stresses of the graph's (d + 2)-cliques
//! (`cliques.rs`, closed form), and for agents no clique covers the SDP stress of their
//! closed neighbourhood (`local.rs`). Then c is improved by multiplicative ascent on
//! log λ_min(Ω_ff) − log λ_max(Ω_ff): with unit eigenvectors u of Ω_ff,
//! ∂λ/∂cₜ = uᵀ(Ωₜ)_ff u (for a clique term (bᵀu)², leaders' entries of u being 0); the
//! few smallest eigenpairs come from Lanczos on Ω_ff⁻¹ (sparse Cholesky), the largest
//! from Lanczos on Ω_ff, and a soft minimum / maximum over them keeps the step from
//! chasing one eigenvector of a cluster. The step length adapts (longer after a gain,
//! halved and restarted from the best c after a loss); the best c is kept. Deterministic.
//!
//! The result is scaled to ‖w‖₂ = 1 like every designed stress (its scale is chosen
//! separately, `scale.rs`) and passes the same checks (Ω ⪰ 0, rank n − d − 1, Ω_ff ≻ 0).

use nalgebra::{DMatrix, DVector};

use super::cliques::{adjacency, clique_terms, Term};
use super::error::StressError;
use super::evaluate::evaluate_weights;
use super::halves::both;
use super::lanczos::lanczos_pairs;
use super::local::neighbourhood_term;
use super::problem::{
    centered, diagonal_of, leaders_span, normalized, validate, Problem as Inputs,
};
use super::result::{Conditioning, StressDesign};
use super::sparse::SymSparse;
use super::symsparse::Analysis;

/// The method's name in `formation.stress_method`.
pub const NAME: &str = "conditioned";
/// One line for the README and error messages.
pub const HELP: &str = "clique and neighbourhood stresses weighted for cond(Ω_ff); large n";

/// The registry's entry point: the design with its [`Conditioning`] figures.
pub fn design(
    positions: &DMatrix<f64>,
    edges: &[(usize, usize)],
    leaders: &[usize],
) -> Result<StressDesign, StressError> {
    let (mut design, conditioning) = design_stress_conditioned(positions, edges, leaders)?;
    design.conditioning = conditioning;
    Ok(design)
}

/// Cliques looked at before the clique terms are given up for neighbourhood terms
/// (a graph that dense is small or a hub, and the SDP terms serve it).
const CLIQUE_CAP: usize = 2_000_000;
/// Iterations of the first-order method at most, for up to [`FULL_UNTIL`] followers.
const ITERATIONS: usize = 60;
/// Above this many followers the iterations are cut to ITERATIONS·FULL_UNTIL/f (at
/// least [`MIN_ITERATIONS`]): each costs a sparse Cholesky factor of Ω_ff and ~40
/// solves, so at 10,000 agents 60 of them took 13 of the design's 15 CPU seconds
/// (issue 21.5); the first iterations gain the most (measured in BENCHMARKS.md).
const FULL_UNTIL: usize = 2_000;
const MIN_ITERATIONS: usize = 12;
/// Stop when the ratio gained less than this (relative) over [`PATIENCE`] iterations.
const STALL: f64 = 0.01;
const PATIENCE: usize = 10;
/// Lanczos steps per eigenpair estimate inside the loop (the final check uses more).
const STEPS: usize = 40;
/// Eigenpairs at each end whose soft minimum / maximum is followed.
const PAIRS: usize = 4;
/// Sharpness of the soft minimum and maximum (relative to λ_min, λ_max).
const SOFT: f64 = 20.0;
/// First step length of log c (the largest |gradient| moves by this much).
const STEP: f64 = 0.3;

/// Designs the conditioned stress (see the module doc). Same arguments, validation and
/// errors as [`super::design_stress_local`]; returns the design and how the
/// conditioning went (`None` when there was nothing to condition).
pub fn design_stress_conditioned(
    positions: &DMatrix<f64>,
    edges: &[(usize, usize)],
    leaders: &[usize],
) -> Result<(StressDesign, Option<Conditioning>), StressError> {
    let prob = validate(positions, edges, leaders)?;
    leaders_span(positions, leaders)?;
    let (n, dp, m) = (prob.n, prob.dp, prob.edges.len());
    if n == dp + 1 {
        let design = evaluate_weights(vec![0.0; m], vec![0.0; n], &prob, positions, true, None)?;
        return Ok((design, None));
    }
    let (mut pc, rms) = centered(&normalized(positions));
    pc /= rms;
    let adj = adjacency(n, &prob.edges);
    let (mut terms, uncovered) = clique_terms(&pc, &adj, CLIQUE_CAP)?;
    let cliques = terms.len();
    for v in uncovered {
        let entries = neighbourhood_term(&pc, v, &adj)?;
        if !entries.is_empty() {
            terms.push(term_of(entries, &prob.edges));
        }
    }
    // Positive weights cannot change the null space of Σ cₜΩₜ: whether the terms
    // localize the followers (rank n − d − 1, Ω_ff ≻ 0) is the same at every c > 0, so
    // the full check of the conditioned result decides it (it used to be checked once
    // more at equal weights first: a whole sparse check, ~15 % of the design's CPU at
    // 10,000 agents, `perf`).
    if !terms.is_empty() {
        let (back, result) = condition(terms, cliques, &prob, positions);
        if result.is_ok() {
            return result;
        }
        terms = back;
    }
    // The cliques and the uncovered agents' neighbourhoods are not enough: add every
    // agent's neighbourhood stress, as the local method does.
    for v in 0..n {
        let entries = neighbourhood_term(&pc, v, &adj)?;
        if !entries.is_empty() {
            terms.push(term_of(entries, &prob.edges));
        }
    }
    condition(terms, cliques, &prob, positions).1
}

/// A checked design and how its conditioning went.
type Designed = Result<(StressDesign, Option<Conditioning>), StressError>;

/// The terms weighted by the ascent and the result checked; the terms are given back
/// (for another try with more of them if the check fails).
fn condition(
    terms: Vec<Term>,
    cliques: usize,
    prob: &Inputs,
    positions: &DMatrix<f64>,
) -> (Vec<Term>, Designed) {
    let n = prob.n;
    let problem = Problem::new(terms, &prob.edges, n, &prob.followers);
    let start = problem.ends(&vec![1.0; problem.terms.len()]);
    let (c, conditioning) = match start {
        Some(ends) => {
            let initial_condition = ends.lambda_max / ends.lambda_min;
            let (c, best, iterations) = problem.optimize(ends);
            let conditioning = Conditioning {
                initial_condition,
                condition: 1.0 / best,
                iterations,
                clique_terms: cliques,
                neighbourhood_terms: problem.terms.len() - cliques,
            };
            (c, Some(conditioning))
        }
        None => (vec![1.0; problem.terms.len()], None),
    };
    let mut w = problem.weights(&c);
    let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm > 0.0 {
        for x in &mut w {
            *x /= norm;
        }
    }
    let diag = diagonal_of(n, &prob.edges, &w);
    let checked = evaluate_weights(w, diag, prob, positions, false, None).map_err(|e| match e {
        StressError::NotPsd { .. }
        | StressError::WrongRank { .. }
        | StressError::SingularOmegaFf { .. } => StressError::LocalStressFails {
            without: 0,
            agents: n,
            source: Box::new(e),
        },
        other => other,
    });
    (problem.terms, checked.map(|design| (design, conditioning)))
}

/// A neighbourhood term from its (edge, weight) entries.
fn term_of(entries: Vec<(usize, f64)>, edges: &[(usize, usize)]) -> Term {
    let mut agents: Vec<usize> = entries
        .iter()
        .flat_map(|&(e, _)| [edges[e].0, edges[e].1])
        .collect();
    agents.sort_unstable();
    agents.dedup();
    Term {
        agents,
        entries,
        b: Vec::new(),
    }
}

/// The edge weights Σₜ cₜ wₜ of the terms.
fn weights_of(terms: &[Term], edges: &[(usize, usize)], c: &[f64]) -> Vec<f64> {
    let mut w = vec![0.0; edges.len()];
    for (t, &ct) in terms.iter().zip(c) {
        for &(e, x) in &t.entries {
            w[e] += ct * x;
        }
    }
    w
}

/// Ω_ff(c) = (Σₜ cₜ Ωₜ)_ff.
fn omega_ff_of(
    terms: &[Term],
    edges: &[(usize, usize)],
    n: usize,
    followers: &[usize],
    c: &[f64],
) -> SymSparse {
    let w = weights_of(terms, edges, c);
    let diag = diagonal_of(n, edges, &w);
    SymSparse::stress(edges, &w, &diag).principal(followers)
}

/// The terms and the followers' indexing, to evaluate Ω_ff(c) and its gradient.
struct Problem<'a> {
    terms: Vec<Term>,
    edges: &'a [(usize, usize)],
    n: usize,
    followers: &'a [usize],
    /// Row of each agent in Ω_ff (usize::MAX for leaders).
    row: Vec<usize>,
    /// The order and symbolic factor of Ω_ff's pattern (the same for every c > 0).
    analysis: Analysis,
}

/// Soft extreme eigenpairs of Ω_ff(c).
struct Ends {
    lambda_min: f64,
    lambda_max: f64,
    /// (weight, eigenvector) at the small end and at the large end.
    small: Vec<(f64, DVector<f64>)>,
    large: Vec<(f64, DVector<f64>)>,
}

impl<'a> Problem<'a> {
    fn new(
        terms: Vec<Term>,
        edges: &'a [(usize, usize)],
        n: usize,
        followers: &'a [usize],
    ) -> Self {
        let mut row = vec![usize::MAX; n];
        for (k, &f) in followers.iter().enumerate() {
            row[f] = k;
        }
        let analysis = omega_ff_of(&terms, edges, n, followers, &vec![1.0; terms.len()]).analyse();
        Problem {
            terms,
            edges,
            n,
            followers,
            row,
            analysis,
        }
    }

    fn weights(&self, c: &[f64]) -> Vec<f64> {
        weights_of(&self.terms, self.edges, c)
    }

    fn omega_ff(&self, c: &[f64]) -> SymSparse {
        omega_ff_of(&self.terms, self.edges, self.n, self.followers, c)
    }

    fn ends(&self, c: &[f64]) -> Option<Ends> {
        let ff = self.omega_ff(c);
        let nf = ff.n;
        if nf == 0 {
            return None;
        }
        // The two ends on the two cores: Lanczos on Ω_ff⁻¹ (a factor and STEPS solves)
        // here, on Ω_ff (STEPS products) beside it; each is what it was alone.
        let (inv, top) = both(
            || {
                self.analysis
                    .factor(&ff, 0.0)
                    .map(|factor| lanczos_pairs(nf, STEPS, PAIRS, |x| factor.solve_vec(x)))
            },
            || lanczos_pairs(nf, STEPS, PAIRS, |x| ff.apply(x)),
        );
        let (inv, inv_vecs) = inv?.ok()?;
        let (top, top_vecs) = top.ok()?;
        // The vectors are those of the last PAIRS values.
        let first = inv.len() - inv_vecs.len();
        let small: Vec<(f64, DVector<f64>)> = inv[first..]
            .iter()
            .zip(inv_vecs)
            .filter(|(&mu, _)| mu > 0.0)
            .map(|(&mu, u)| (1.0 / mu, u))
            .collect();
        let first = top.len() - top_vecs.len();
        let large: Vec<(f64, DVector<f64>)> = top[first..].iter().copied().zip(top_vecs).collect();
        let lambda_min = small.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
        let lambda_max = large.iter().map(|p| p.0).fold(0.0, f64::max);
        if !(lambda_min.is_finite() && lambda_min > 0.0 && lambda_max > 0.0) {
            return None;
        }
        let soft = |pairs: Vec<(f64, DVector<f64>)>, at: f64, sign: f64| {
            let raw: Vec<f64> = pairs
                .iter()
                .map(|p| (sign * SOFT * (p.0 - at) / at).exp())
                .collect();
            let total: f64 = raw.iter().sum();
            pairs
                .into_iter()
                .zip(raw)
                .map(|((_, u), r)| (r / total, u))
                .collect()
        };
        Some(Ends {
            small: soft(small, lambda_min, -1.0),
            large: soft(large, lambda_max, 1.0),
            lambda_min,
            lambda_max,
        })
    }

    /// uᵀ(Ωₜ)_ff u for the follower vector `u` (leaders' entries 0).
    fn quadratic(&self, t: &Term, u: &DVector<f64>) -> f64 {
        let at = |agent: usize| match self.row[agent] {
            usize::MAX => 0.0,
            r => u[r],
        };
        if !t.b.is_empty() {
            let s: f64 = t.agents.iter().zip(&t.b).map(|(&a, &b)| b * at(a)).sum();
            return s * s;
        }
        t.entries
            .iter()
            .map(|&(e, w)| {
                let (i, j) = self.edges[e];
                let d = at(i) - at(j);
                w * d * d
            })
            .sum()
    }

    /// The gradient of log λ_min − log λ_max with respect to every cₜ.
    fn gradient(&self, ends: &Ends) -> Vec<f64> {
        // The eigenvectors side by side, one row per follower and a zero row for the
        // leaders, so that a clique term reads each of its agents once (one cache line)
        // rather than once per eigenvector: the same products and sums as `quadratic`.
        let pairs: Vec<&(f64, DVector<f64>)> = ends.small.iter().chain(&ends.large).collect();
        let (k, nf) = (pairs.len(), self.followers.len());
        let mut packed = vec![0.0; (nf + 1) * k];
        for (q, (_, u)) in pairs.iter().enumerate() {
            for (r, &x) in u.iter().enumerate() {
                packed[r * k + q] = x;
            }
        }
        let at = |agent: usize| match self.row[agent] {
            usize::MAX => nf * k,
            r => r * k,
        };
        let split = ends.small.len();
        let of = |t: &Term| {
            if t.b.is_empty() {
                let small: f64 = ends
                    .small
                    .iter()
                    .map(|(w, u)| w * self.quadratic(t, u))
                    .sum();
                let large: f64 = ends
                    .large
                    .iter()
                    .map(|(w, u)| w * self.quadratic(t, u))
                    .sum();
                return small / ends.lambda_min - large / ends.lambda_max;
            }
            let rows: [usize; 8] = std::array::from_fn(|x| t.agents.get(x).map_or(0, |&a| at(a)));
            let term = |q: usize, w: f64| {
                let s: f64 = if t.agents.len() <= 8 {
                    rows[..t.agents.len()]
                        .iter()
                        .zip(&t.b)
                        .map(|(&r, &b)| b * packed[r + q])
                        .sum()
                } else {
                    t.agents
                        .iter()
                        .zip(&t.b)
                        .map(|(&a, &b)| b * packed[at(a) + q])
                        .sum()
                };
                w * (s * s)
            };
            let small: f64 = pairs[..split]
                .iter()
                .enumerate()
                .map(|(q, p)| term(q, p.0))
                .sum();
            let large: f64 = pairs[split..]
                .iter()
                .enumerate()
                .map(|(q, p)| term(split + q, p.0))
                .sum();
            small / ends.lambda_min - large / ends.lambda_max
        };
        // Two halves of the terms on the two cores (each entry computed as alone).
        let (first, second) = self.terms.split_at(self.terms.len() / 2);
        let (mut grad, tail) = both(
            || first.iter().map(of).collect::<Vec<f64>>(),
            || second.iter().map(of).collect::<Vec<f64>>(),
        );
        grad.extend(tail);
        grad
    }

    /// Multiplicative ascent from c = 1, whose extreme eigenpairs are `ends`: the best
    /// c, its ratio and the iterations run. Each iteration tries one step along the
    /// gradient at the best c so far; a gain is kept and lengthens the next step, a
    /// loss halves it.
    fn optimize(&self, ends: Ends) -> (Vec<f64>, f64, usize) {
        let mut best = vec![1.0; self.terms.len()];
        let mut ratio = ends.lambda_min / ends.lambda_max;
        let mut grad = self.gradient(&ends);
        let mut history = vec![ratio];
        let mut step = STEP;
        let mut iterations = 0;
        let nf = self.followers.len();
        let budget = if nf <= FULL_UNTIL {
            ITERATIONS
        } else {
            (ITERATIONS * FULL_UNTIL / nf).max(MIN_ITERATIONS)
        };
        while iterations < budget {
            iterations += 1;
            let gmax = grad.iter().fold(0.0_f64, |a, &x| a.max(x.abs()));
            if !(gmax > 0.0 && gmax.is_finite()) {
                break;
            }
            let trial: Vec<f64> = best
                .iter()
                .zip(&grad)
                .map(|(c, g)| c * (step * g / gmax).exp())
                .collect();
            match self.ends(&trial) {
                Some(e) if e.lambda_min / e.lambda_max > ratio => {
                    ratio = e.lambda_min / e.lambda_max;
                    grad = self.gradient(&e);
                    best = trial;
                    step *= 1.2;
                }
                _ => step *= 0.5,
            }
            history.push(ratio);
            if history.len() > PATIENCE
                && ratio < history[history.len() - 1 - PATIENCE] * (1.0 + STALL)
            {
                break;
            }
        }
        (best, ratio, iterations)
    }
}

#[cfg(test)]
#[path = "conditioned_tests.rs"]
mod tests;
