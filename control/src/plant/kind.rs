//! What a plant is to the registry: a name, a help text, its parameters, the check
//! that it fits the designed (A, B), how it starts, steps and reports itself.
//!
//! Why this exists: every plant file implements [`PlantKind`] and `mod.rs` lists the
//! plants once; the scenario loader, the slice, the traces and the reports handle a
//! plant only through this trait and the neutral data it produces (its parameters as
//! a [`wire::Spec`], its trace columns and its figures as named values), so a new
//! plant is one file plus one line.

use nalgebra::{DMatrix, DVector};
use wire::Extras;

use crate::params::{Param, Params};

/// One plant variant (see `mod.rs` for the registry).
pub trait PlantKind: Sized + Copy + PartialEq + std::fmt::Debug {
    /// The name in `[plant] model = "…"` and in a slice.
    const NAME: &'static str;
    /// One line for the README and error messages.
    const HELP: &'static str;
    /// The `[plant]` parameters it reads (beyond `model`).
    const PARAMS: &'static [Param];
    /// The trace columns it adds after the state (e.g. a heading and a speed).
    const TRACE_COLUMNS: &'static [&'static str];

    /// The running plant of one agent.
    type State: Clone + std::fmt::Debug;

    /// The model with the values of `params`, checked; errors name the parameter
    /// (`min_speed must be > 0, …`) and are reported under `plant.<param>`.
    fn from_params(params: &Params) -> Result<Self, (&'static str, String)>;

    /// Its parameter values, as a slice's spec carries them (none by default).
    fn params(&self) -> Vec<(String, f64)> {
        Vec::new()
    }

    /// Whether it can run with the linear model (A, B) the controller was designed
    /// for; the message says why not (any model by default).
    fn check(&self, _a: &DMatrix<f64>, _b: &DMatrix<f64>) -> Result<(), String> {
        Ok(())
    }

    /// The plant at the initial state `p0`, and the initial pᵢ it gives (p0 itself,
    /// or p0 up to rounding for a plant with states of its own).
    fn start(
        &self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        p0: DVector<f64>,
    ) -> (Self::State, DVector<f64>);

    /// One step of length `dt` under the input `u`, held over the step; `p` is pᵢ(tₖ)
    /// on entry and pᵢ(tₖ₊₁) on return.
    fn step(state: &mut Self::State, dt: f64, u: &DVector<f64>, p: &mut DVector<f64>);

    /// Puts the plant at state `p` (a restarted agent resuming from its last sample);
    /// `p` may be adjusted to what the plant can represent.
    fn reset_to(state: &mut Self::State, p: &mut DVector<f64>);

    /// The values of [`PlantKind::TRACE_COLUMNS`] now.
    fn trace_values(state: &Self::State) -> Vec<f64>;

    /// Its figures after `steps` instants of `dt`, for the report (named values).
    fn report(state: &Self::State, steps: u64, dt: f64) -> Extras;
}
