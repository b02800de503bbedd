//! Agent dynamics of a generated scenario: A, B, R₁, and where the positions sit in the
//! state.
//!
//! Why this exists: the formation lives in R^dim (positions), but the state of (1) may
//! carry more than positions (a double integrator's velocities). The plant decides the
//! state dimension d, the `position_components`, how a nominal position becomes a state
//! row (zeros in the velocity components, as `configs/case2-output.toml` does) and how a
//! transformation of positions (Γ_pos, b_pos) becomes a d×d Γ and a length-d b whose
//! targets are reachable (Remark 3: zero velocity at the target).

use nalgebra::DMatrix;

/// The dynamics ṗᵢ = Apᵢ + Buᵢ of every agent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plant {
    /// ṗ = u in R^dim: A = 0, B = I.
    SingleIntegrator,
    /// Per axis (x, v): ẋ = v, v̇ = u; state (x₁, v₁, x₂, v₂, …), d = 2·dim.
    DoubleIntegrator,
    /// ṗ = Ap + u with A a rotation generator (2-D: [[0, 1], [−1, 0]]; 3-D: the same in
    /// the x–y plane, 0 along z), B = I: marginally stable, what the benchmarks used.
    Rotating,
}

impl Plant {
    pub fn name(self) -> &'static str {
        match self {
            Plant::SingleIntegrator => "single-integrator",
            Plant::DoubleIntegrator => "double-integrator",
            Plant::Rotating => "rotating",
        }
    }

    /// State dimension d for positions in R^dim.
    pub fn state_dim(self, dim: usize) -> usize {
        match self {
            Plant::DoubleIntegrator => 2 * dim,
            Plant::SingleIntegrator | Plant::Rotating => dim,
        }
    }

    /// 0-based state components that carry the positions, in axis order.
    pub fn position_components(self, dim: usize) -> Vec<usize> {
        match self {
            Plant::DoubleIntegrator => (0..dim).map(|a| 2 * a).collect(),
            Plant::SingleIntegrator | Plant::Rotating => (0..dim).collect(),
        }
    }

    /// A (d×d).
    pub fn a(self, dim: usize) -> DMatrix<f64> {
        let d = self.state_dim(dim);
        let mut a = DMatrix::zeros(d, d);
        match self {
            Plant::SingleIntegrator => {}
            Plant::DoubleIntegrator => {
                for axis in 0..dim {
                    a[(2 * axis, 2 * axis + 1)] = 1.0;
                }
            }
            Plant::Rotating => {
                a[(0, 1)] = 1.0;
                a[(1, 0)] = -1.0;
            }
        }
        a
    }

    /// B (d×dim): one input per axis.
    pub fn b(self, dim: usize) -> DMatrix<f64> {
        let d = self.state_dim(dim);
        let mut b = DMatrix::zeros(d, dim);
        for axis in 0..dim {
            let row = match self {
                Plant::DoubleIntegrator => 2 * axis + 1,
                Plant::SingleIntegrator | Plant::Rotating => axis,
            };
            b[(row, axis)] = 1.0;
        }
        b
    }

    /// The state row of a nominal position: the position in the position components,
    /// zero elsewhere.
    pub fn embed_vector(self, position: &[f64]) -> Vec<f64> {
        let dim = position.len();
        let mut row = vec![0.0; self.state_dim(dim)];
        for (c, &x) in self.position_components(dim).into_iter().zip(position) {
            row[c] = x;
        }
        row
    }

    /// The d×d Γ acting as `g` (dim×dim) on the positions and mapping everything else
    /// to zero (targets at rest).
    pub fn embed_matrix(self, g: &DMatrix<f64>) -> DMatrix<f64> {
        let dim = g.nrows();
        let comps = self.position_components(dim);
        let d = self.state_dim(dim);
        let mut out = DMatrix::zeros(d, d);
        for (r, &cr) in comps.iter().enumerate() {
            for (c, &cc) in comps.iter().enumerate() {
                out[(cr, cc)] = g[(r, c)];
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compensation::Compensation;
    use crate::riccati::state_feedback;

    #[test]
    fn double_integrator_matches_case_2() {
        let p = Plant::DoubleIntegrator;
        let a = p.a(2);
        let b = p.b(2);
        let want_a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0., 1., 0., 0., 0., 0., 0., 0., 0., 0., 0., 1., 0., 0., 0., 0.,
            ],
        );
        let want_b = DMatrix::from_row_slice(4, 2, &[0., 0., 1., 0., 0., 0., 0., 1.]);
        assert_eq!(a, want_a);
        assert_eq!(b, want_b);
        assert_eq!(p.position_components(2), vec![0, 2]);
        assert_eq!(p.embed_vector(&[3.0, -1.0]), vec![3.0, 0.0, -1.0, 0.0]);
        assert_eq!(p.position_components(3), vec![0, 2, 4]);
    }

    /// Every plant's design goes through: the CARE has a stabilizing solution (also for
    /// A = 0) and the embedded targets are reachable with a constant compensation.
    #[test]
    fn every_plant_designs_and_reaches_embedded_targets() {
        for plant in [
            Plant::SingleIntegrator,
            Plant::DoubleIntegrator,
            Plant::Rotating,
        ] {
            for dim in [2, 3] {
                let a = plant.a(dim);
                let b = plant.b(dim);
                let d = plant.state_dim(dim);
                let r1 = DMatrix::identity(d, d);
                let (_p, k) = state_feedback(&a, &b, &r1).unwrap_or_else(|e| {
                    panic!("{} in {dim}-D: {e}", plant.name());
                });
                let comp = Compensation::new(&a, &b, &k).unwrap();
                let g = DMatrix::from_fn(dim, dim, |r, c| (r * dim + c) as f64 - 1.5);
                let target = plant.embed_matrix(&g)
                    * nalgebra::DVector::from_vec(plant.embed_vector(&vec![1.0; dim]));
                comp.v_for(&target).unwrap();
            }
        }
    }
}
