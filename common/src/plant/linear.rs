//! The linear plant ṗ = Ap + Bu (1), one forward-Euler step per instant.
//!
//! Why this exists: it is the paper's model and the project's default; the
//! arithmetic (Ap summed by `control::linalg`'s fixed order, then + Bu) is the one the
//! control core always used, so runs on the linear plant keep their bits.

use nalgebra::{DMatrix, DVector};

use crate::control::linalg::{euler, matvec};

/// A and B of (1).
#[derive(Debug, Clone)]
pub struct Linear {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
}

impl Linear {
    pub fn new(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Linear {
        Linear {
            a: a.clone(),
            b: b.clone(),
        }
    }

    /// p ← p + dt (Ap + Bu).
    pub fn step(&self, dt: f64, u: &DVector<f64>, p: &mut DVector<f64>) {
        let bu = matvec(&self.b, u);
        let mut dp = matvec(&self.a, p);
        for i in 0..dp.len() {
            dp[i] += bu[i];
        }
        euler(p, dt, &dp);
    }
}
