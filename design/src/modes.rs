//! How fast a design can form: the slowest mode of the closed loop and how far the
//! followers are from the leaders, predicted before any run.
//!
//! Why this exists: a swarm whose followers' slowest mode takes hours looks, after a
//! 60-second run, like a swarm that does not work. The linearization of the closed loop
//! with the gains at their initial values has three families of modes:
//! - the compensation estimator θ̇_f = −(Ω_ff D ⊗ I)θ_f of (9), at D = d₀I: rates
//!   d₀·λ(Ω_ff) (Ω_ff already scaled), the slowest d₀·λ_min(Ω_ff);
//! - the agents' own loop A + BK of (9) (ξ̇_f, ė_p), rates −Re λ(A + BK);
//! - in the output-based scheme the observer error δ̇ = (A + FC)δ of (45).
//!
//! The followers' formation error follows the slowest of them (dᵢ only grow, so the
//! estimator gets faster, never slower, than predicted). The hop count from each
//! follower to its nearest leader says why the estimator is slow when it is: λ_min(Ω_ff)
//! falls roughly as the fourth power of that distance (a stress annihilates affine
//! functions, like a fourth-order operator).

use std::collections::VecDeque;

use nalgebra::DMatrix;

/// A run should last this many of the slowest time constants (e⁻⁵ ≈ 0.7 % of the
/// initial error remains).
pub const FEW_TIME_CONSTANTS: f64 = 5.0;

/// The slowest rates of the three families (1/s, positive when stable).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Modes {
    /// d₀·λ_min(Ω_ff); `None` without followers.
    pub estimator: Option<f64>,
    /// min −Re λ(A + BK).
    pub state: f64,
    /// min −Re λ(A + FC) (output-based scheme).
    pub observer: Option<f64>,
}

impl Modes {
    /// The slowest rate of them all.
    pub fn slowest(&self) -> f64 {
        [Some(self.state), self.estimator, self.observer]
            .into_iter()
            .flatten()
            .fold(f64::INFINITY, f64::min)
    }

    /// 1 / the slowest rate, seconds.
    pub fn time_constant_s(&self) -> f64 {
        1.0 / self.slowest()
    }

    /// Which family is the slowest, in words.
    pub fn limited_by(&self) -> &'static str {
        let slowest = self.slowest();
        if self.estimator == Some(slowest) {
            "the followers' compensation estimator (d₀·λ_min(Ω_ff))"
        } else if self.observer == Some(slowest) {
            "the observer (A + FC)"
        } else {
            "the agents' own loop (A + BK)"
        }
    }

    /// A warning when a run of `duration_s` is shorter than [`FEW_TIME_CONSTANTS`] of
    /// the slowest mode, saying what limits it.
    pub fn warning(&self, duration_s: f64) -> Option<String> {
        let tau = self.time_constant_s();
        (duration_s < FEW_TIME_CONSTANTS * tau).then(|| {
            format!(
                "the slowest mode is ~{} s ({}); this scenario lasts {duration_s} s, less \
                 than {FEW_TIME_CONSTANTS} of them: the formation may not have formed by \
                 the end",
                round_sig(tau),
                self.limited_by()
            )
        })
    }
}

/// `x` to two significant digits, as a plain number (3,000 not 3.0e3).
fn round_sig(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x <= 0.0 {
        return "0".into();
    }
    let digits = x.log10().floor() as i32;
    let unit = 10f64.powi(digits - 1);
    let r = (x / unit).round() * unit;
    if digits >= 1 {
        format!("{r:.0}")
    } else {
        format!("{:.*}", (1 - digits) as usize, r)
    }
}

/// The slowest rate of a continuous-time matrix: min −Re λ.
fn slowest_rate(m: &DMatrix<f64>) -> f64 {
    m.complex_eigenvalues()
        .iter()
        .map(|z| -z.re)
        .fold(f64::INFINITY, f64::min)
}

/// The modes of a design: `a_bk` = A + BK, `a_fc` = A + FC (output-based), λ_min(Ω_ff)
/// of the stress in force, d₀.
pub fn modes(
    a_bk: &DMatrix<f64>,
    a_fc: Option<&DMatrix<f64>>,
    lambda_min_ff: Option<f64>,
    d0: f64,
) -> Modes {
    Modes {
        estimator: lambda_min_ff.map(|l| d0 * l),
        state: slowest_rate(a_bk),
        observer: a_fc.map(slowest_rate),
    }
}

/// Whether forward Euler at `dt` is stable on ẋ = M x: every |1 + dt·λ| < 1.
pub fn euler_stable(m: &DMatrix<f64>, dt: f64) -> bool {
    m.complex_eigenvalues()
        .iter()
        .all(|z| ((1.0 + dt * z.re).powi(2) + (dt * z.im).powi(2)) < 1.0)
}

/// For every agent (0-based) the number of hops to its nearest leader over the
/// undirected `edges` (0 for leaders, `None` if no leader is reachable).
pub fn hops_to_leaders(
    n: usize,
    edges: &[(usize, usize)],
    is_leader: impl Fn(usize) -> bool,
) -> Vec<Option<usize>> {
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &(i, j) in edges {
        adj[i].push(j);
        adj[j].push(i);
    }
    let mut hops = vec![None; n];
    let mut queue = VecDeque::new();
    for (v, h) in hops.iter_mut().enumerate() {
        if is_leader(v) {
            *h = Some(0);
            queue.push_back(v);
        }
    }
    while let Some(v) = queue.pop_front() {
        let next = hops[v].map(|h| h + 1);
        for &u in &adj[v] {
            if hops[u].is_none() {
                hops[u] = next;
                queue.push_back(u);
            }
        }
    }
    hops
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slowest_family_and_the_warning() {
        let a_bk = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, -1.7320508]);
        let m = modes(&a_bk, None, Some(1e-4), 6.0);
        assert!((m.estimator.unwrap() - 6e-4).abs() < 1e-15);
        assert!((m.state - 0.8660254).abs() < 1e-6);
        assert_eq!(m.slowest(), m.estimator.unwrap());
        assert!(m.limited_by().contains("estimator"));
        let w = m.warning(60.0).unwrap();
        assert!(w.contains("~1700 s") && w.contains("60 s"), "{w}");
        assert!(m.warning(10_000.0).is_none());
        let fast = modes(&a_bk, None, Some(1.0), 6.0);
        assert!(fast.limited_by().contains("A + BK"));
        assert!(fast.warning(10.0).is_none());
    }

    #[test]
    fn euler_stability_of_a_loop() {
        let m = DMatrix::from_row_slice(1, 1, &[-150.0]);
        assert!(euler_stable(&m, 0.01));
        assert!(!euler_stable(&m, 0.02));
    }

    #[test]
    fn hops_from_the_nearest_leader() {
        // A path 0 - 1 - 2 - 3 - 4 with leaders 0 and 4, and an isolated agent 5.
        let edges = [(0, 1), (1, 2), (2, 3), (3, 4)];
        let h = hops_to_leaders(6, &edges, |v| v == 0 || v == 4);
        assert_eq!(h, vec![Some(0), Some(1), Some(2), Some(1), Some(0), None]);
    }

    #[test]
    fn rounding_to_two_digits() {
        assert_eq!(round_sig(3693.0), "3700");
        assert_eq!(round_sig(12.34), "12");
        assert_eq!(round_sig(0.5678), "0.57");
    }
}
