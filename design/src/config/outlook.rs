//! What a validated swarm's design promises before it runs: its slowest mode, the
//! followers' distance in hops from the leaders, the stress's scale against the
//! admissible range, and the warnings `design`, `simulate` and `run` print.
//!
//! Why this exists: the numbers live in `design::modes` and `design::scale` as plain
//! functions; this is where they meet the swarm's matrices, graph and duration.

use super::{Role, Scheme, Swarm};
use crate::modes::{self, Modes};

impl Swarm {
    /// The slowest modes of the closed loop with the gains at their initial values.
    pub fn modes(&self) -> Modes {
        let sys = &self.system;
        let a_bk = &sys.a + &sys.b * &sys.k_gain;
        let a_fc = match (&sys.f_gain, &sys.c, self.scheme) {
            (Some(f), Some(c), Scheme::Output) => Some(&sys.a + f * c),
            _ => None,
        };
        modes::modes(
            &a_bk,
            a_fc.as_ref(),
            self.stress.omega_ff_min(),
            self.adaptive.d0,
        )
    }

    /// Hops from every agent to its nearest leader (0 for leaders).
    pub fn hops_to_leaders(&self) -> Vec<Option<usize>> {
        modes::hops_to_leaders(self.n, &self.edges, |v| self.roles[v] == Role::Leader)
    }

    /// What may keep a run of `duration_s` from forming, one sentence each: the stress
    /// scale beyond the admissible range, an Euler step that is unstable on A + BK, a
    /// slowest mode too long for the duration.
    pub fn warnings(&self, duration_s: f64) -> Vec<String> {
        let mut out = Vec::new();
        let sc = &self.stress_scale;
        if !sc.admissible() {
            out.push(format!(
                "formation.stress_scale = {}: dt·s·λ_max(Ω_ff)·max dᵢ is predicted to reach \
                 {:.2}, {} (admissible: s ≤ {:.4}, stability limit ≈ {:.4}; \
                 stress_scale = \"auto\" chooses the admissible maximum)",
                sc.scale,
                sc.q,
                if sc.beyond_limit() {
                    "beyond the stability limit 2 of the Euler step: the run is expected to diverge"
                } else {
                    "above the margin 1 (half the stability limit 2)"
                },
                sc.admissible,
                sc.limit
            ));
        }
        let sys = &self.system;
        let a_bk = &sys.a + &sys.b * &sys.k_gain;
        if !modes::euler_stable(&a_bk, self.dt) {
            out.push(format!(
                "forward Euler at dt = {} s is unstable on A + BK (some |1 + dt·λ| ≥ 1): \
                 use a smaller simulation.dt",
                self.dt
            ));
        }
        if let Some(w) = self.modes().warning(duration_s) {
            out.push(w);
        }
        out
    }
}
