//! Whether a run formed: its largest error against a tolerance relative to the size of
//! the formation, and since when it stayed within it (t_ε).
//!
//! Why this exists: a final error says nothing by itself (11.7 is large for a formation
//! 20 across, small for one 2000 across), and a run that blows up must not look like one
//! that formed. The tolerance is `--tolerance` times the diameter of the target
//! formation in force at the end (its position components); the error at an instant is
//! the largest ‖pᵢ − (Γaᵢ + b)‖ over all agents against the targets in force then.
//! Sans-IO: the caller feeds the error of each instant (or trace row) it has.

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use design::config::{Plan, Swarm};

/// The default relative tolerance (`--tolerance`).
pub const DEFAULT_TOLERANCE: f64 = 1e-2;

/// How close a run came to its formation, as `report.json` records it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Formed {
    /// The tolerance relative to the diameter (`--tolerance`).
    pub tolerance_rel: f64,
    /// Diameter of the final target formation: the largest distance between two agents'
    /// target positions (position components only).
    pub diameter: f64,
    /// tolerance_rel × diameter.
    pub tolerance: f64,
    /// The largest ‖pᵢ − (Γaᵢ + b)‖ over all agents at the end.
    pub final_error: f64,
    /// final_error ≤ tolerance.
    pub converged: bool,
    /// The first time from which the error stayed within the tolerance to the end, s
    /// (null if it did not converge, or if the run kept no trace to tell).
    pub t_eps_s: Option<f64>,
    /// The spacing of the instants t_ε was judged on, s (dt, or the trace's row spacing).
    pub resolution_s: f64,
}

/// The largest distance between two rows of `targets` on the position components.
pub fn diameter(targets: &[DVector<f64>], components: &[usize]) -> f64 {
    let mut best = 0.0_f64;
    for (a, ta) in targets.iter().enumerate() {
        for tb in &targets[a + 1..] {
            let d2: f64 = components.iter().map(|&c| (ta[c] - tb[c]).powi(2)).sum();
            best = best.max(d2);
        }
    }
    best.sqrt()
}

/// The largest ‖pᵢ − targetᵢ‖ over all agents.
pub fn max_error<'a>(
    p: impl IntoIterator<Item = &'a DVector<f64>>,
    targets: &[DVector<f64>],
) -> f64 {
    p.into_iter()
        .zip(targets)
        .map(|(p, t)| (p - t).norm())
        .fold(0.0, f64::max)
}

/// Follows a run's error instant by instant and says whether and when it formed.
#[derive(Debug, Clone)]
pub struct Tracker {
    tolerance_rel: f64,
    diameter: f64,
    dt: f64,
    /// The last instant whose error was above the tolerance (or not a number).
    last_above: Option<u64>,
    /// The last instant seen and the spacing between instants fed.
    last_seen: Option<u64>,
    spacing: u64,
}

impl Tracker {
    /// For `plan` of `swarm` with the relative tolerance `tolerance_rel`.
    pub fn new(swarm: &Swarm, plan: &Plan, tolerance_rel: f64) -> Tracker {
        let last = &swarm.scenarios[plan.final_scenario()];
        Tracker {
            tolerance_rel,
            diameter: diameter(&last.targets, &swarm.position_components),
            dt: swarm.dt,
            last_above: None,
            last_seen: None,
            spacing: 1,
        }
    }

    pub fn tolerance(&self) -> f64 {
        self.tolerance_rel * self.diameter
    }

    /// The error of instant `k` (instants in increasing order, any spacing).
    pub fn observe(&mut self, k: u64, error: f64) {
        if let Some(prev) = self.last_seen {
            self.spacing = self.spacing.max(k.saturating_sub(prev));
        }
        self.last_seen = Some(k);
        if error.is_nan() || error > self.tolerance() {
            self.last_above = Some(k);
        }
    }

    /// The verdict, with the error at the end of the run (instant `steps`); `traced`
    /// says whether the instants fed cover the run (else t_ε is unknown).
    pub fn finish(mut self, steps: u64, final_error: f64, traced: bool) -> Formed {
        if self.last_seen != Some(steps) {
            self.observe(steps, final_error);
        }
        let tolerance = self.tolerance();
        let converged = final_error <= tolerance;
        let t_eps_s = (converged && traced).then(|| match self.last_above {
            None => 0.0,
            // The first instant fed after the last one above (rows `spacing` apart).
            Some(k) => ((k + self.spacing).min(steps)) as f64 * self.dt,
        });
        Formed {
            tolerance_rel: self.tolerance_rel,
            diameter: self.diameter,
            tolerance,
            final_error,
            converged,
            t_eps_s,
            resolution_s: self.spacing as f64 * self.dt,
        }
    }
}

/// The targets in force at instant `k` of `plan`.
pub fn targets_at<'a>(swarm: &'a Swarm, plan: &Plan, k: usize) -> &'a [DVector<f64>] {
    &swarm.scenarios[plan.segment_at(k).scenario].targets
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tracker(diameter: f64) -> Tracker {
        Tracker {
            tolerance_rel: 0.01,
            diameter,
            dt: 0.01,
            last_above: None,
            last_seen: None,
            spacing: 1,
        }
    }

    #[test]
    fn t_eps_is_the_first_instant_after_the_last_one_above() {
        let mut t = tracker(100.0); // tolerance 1
        for (k, e) in [(0, 5.0), (1, 2.0), (2, 0.5), (3, 1.5), (4, 0.9), (5, 0.2)] {
            t.observe(k, e);
        }
        let f = t.finish(6, 0.1, true);
        assert!(f.converged);
        assert_eq!(f.t_eps_s, Some(0.04));
        assert_eq!(f.tolerance, 1.0);
    }

    #[test]
    fn not_converged_and_not_a_number_are_never_within() {
        let mut t = tracker(100.0);
        t.observe(0, 0.5);
        let f = t.finish(1, 3.0, true);
        assert!(!f.converged && f.t_eps_s.is_none());
        let mut t = tracker(100.0);
        t.observe(0, f64::NAN);
        t.observe(1, 0.5);
        assert_eq!(t.clone().finish(2, 0.5, true).t_eps_s, Some(0.01));
        assert!(!t.finish(2, f64::NAN, true).converged);
    }

    #[test]
    fn rows_of_a_decimated_trace_and_no_trace() {
        let mut t = tracker(100.0);
        for (k, e) in [(0, 9.0), (10, 3.0), (20, 0.5), (30, 0.4)] {
            t.observe(k, e);
        }
        let f = t.clone().finish(35, 0.3, true);
        assert_eq!(f.t_eps_s, Some(0.2));
        assert!((f.resolution_s - 0.1).abs() < 1e-12);
        assert_eq!(t.finish(35, 0.3, false).t_eps_s, None);
        let already = tracker(100.0).finish(10, 0.3, true);
        assert_eq!(already.t_eps_s, Some(0.0));
    }

    #[test]
    fn diameter_on_position_components() {
        let t = vec![
            DVector::from_vec(vec![0.0, 5.0, 0.0]),
            DVector::from_vec(vec![3.0, -7.0, 4.0]),
            DVector::from_vec(vec![1.0, 0.0, 1.0]),
        ];
        assert!((diameter(&t, &[0, 2]) - 5.0).abs() < 1e-12);
    }
}
