//! The external plant: the vehicle lives outside the agent's process (a simulator of
//! the user's own, a hardware-in-the-loop rig, a robot), and this plant only holds
//! what crosses to it.
//!
//! Why this exists: the agent keeps its controller, observer, trigger and adaptive
//! laws; only the true plant's step moves out. So [`External`]'s step does not move
//! pᵢ: it keeps the input uᵢ the law just computed (for the agent to send), and the
//! next pᵢ (state-based) or qᵢ = Cpᵢ (output-based) is what the outside plant
//! measured, handed to the node by the agent (`Node::measure`) before it decides the
//! next instant. The control core stays sans-IO: the Zenoh side is the agent's
//! (`agent/src/plant.rs`, `docs/plant.md`).

use nalgebra::{DMatrix, DVector};
use wire::Extras;

use super::PlantKind;
use crate::params::{Param, Params};

/// The external plant: no parameters of its own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct External;

/// What crossed to and from the outside plant.
#[derive(Debug, Clone, Default)]
pub struct ExternalState {
    /// The input of the last step, to be sent to the plant.
    pub input: Option<DVector<f64>>,
    /// The last measured output qᵢ = Cpᵢ (output-based scheme), the observer's input.
    pub output: Option<DVector<f64>>,
    /// The plant's first measurement: the vehicle at t = 0.
    pub initial: Option<Vec<f64>>,
    /// Measurements applied.
    pub measurements: u64,
}

impl ExternalState {
    /// Notes one applied measurement (the first is the vehicle at t = 0).
    pub fn note(&mut self, values: &[f64]) {
        if self.initial.is_none() {
            self.initial = Some(values.to_vec());
        }
        self.measurements += 1;
    }
}

impl PlantKind for External {
    const NAME: &'static str = "external";
    const HELP: &'static str = "a plant outside the agent's process, over Zenoh: it publishes \
        the measurement, the agent the input (docs/plant.md; `run --plant-cmd`)";
    const PARAMS: &'static [Param] = &[];
    const TRACE_COLUMNS: &'static [&'static str] = &[];
    type State = ExternalState;

    fn from_params(_: &Params) -> Result<Self, (&'static str, String)> {
        Ok(External)
    }

    fn start(
        &self,
        _a: &DMatrix<f64>,
        _b: &DMatrix<f64>,
        p0: DVector<f64>,
    ) -> (ExternalState, DVector<f64>) {
        (ExternalState::default(), p0)
    }

    /// Keeps `u` for the outside plant; pᵢ stays until the next measurement.
    fn step(s: &mut ExternalState, _dt: f64, u: &DVector<f64>, _p: &mut DVector<f64>) {
        s.input = Some(u.clone());
    }

    fn reset_to(_: &mut ExternalState, _p: &mut DVector<f64>) {}

    fn trace_values(_: &ExternalState) -> Vec<f64> {
        Vec::new()
    }

    /// The vehicle at t = 0 as the plant measured it (`initial_0`, `initial_1`, …)
    /// and the measurements applied.
    fn report(s: &ExternalState, _steps: u64, _dt: f64) -> Extras {
        let mut out: Extras = s
            .initial
            .iter()
            .flatten()
            .enumerate()
            .map(|(i, &v)| (format!("initial_{i}"), Some(v)))
            .collect();
        out.push(("measurements".into(), Some(s.measurements as f64)));
        out
    }
}
