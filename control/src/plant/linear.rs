//! The linear plant ṗ = Ap + Bu (1), one forward-Euler step per instant.
//!
//! Why this exists: it is the paper's model and the project's default; the
//! arithmetic (Ap summed by `crate::linalg`'s fixed order, then + Bu) is the one the
//! control core always used, so runs on the linear plant keep their bits.

use nalgebra::{DMatrix, DVector};
use wire::Extras;

use super::PlantKind;
use crate::linalg::{euler, matvec};
use crate::params::{Param, Params};

/// The linear plant: no parameters of its own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linear;

/// A and B of (1).
#[derive(Debug, Clone)]
pub struct LinearState {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
}

impl PlantKind for Linear {
    const NAME: &'static str = "linear";
    const HELP: &'static str = "ṗ = Ap + Bu (1), the paper's model (the default)";
    const PARAMS: &'static [Param] = &[];
    const TRACE_COLUMNS: &'static [&'static str] = &[];
    type State = LinearState;

    fn from_params(_: &Params) -> Result<Self, (&'static str, String)> {
        Ok(Linear)
    }

    fn start(
        &self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        p0: DVector<f64>,
    ) -> (LinearState, DVector<f64>) {
        (
            LinearState {
                a: a.clone(),
                b: b.clone(),
            },
            p0,
        )
    }

    /// p ← p + dt (Ap + Bu).
    fn step(s: &mut LinearState, dt: f64, u: &DVector<f64>, p: &mut DVector<f64>) {
        let bu = matvec(&s.b, u);
        let mut dp = matvec(&s.a, p);
        for i in 0..dp.len() {
            dp[i] += bu[i];
        }
        euler(p, dt, &dp);
    }

    fn reset_to(_: &mut LinearState, _p: &mut DVector<f64>) {}

    fn trace_values(_: &LinearState) -> Vec<f64> {
        Vec::new()
    }

    fn report(_: &LinearState, _steps: u64, _dt: f64) -> Extras {
        Vec::new()
    }
}
