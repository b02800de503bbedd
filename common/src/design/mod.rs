//! Design numerics of the paper, computed once before a run: the Riccati gains of
//! Theorems 1 and 3, the stress matrix of the communication graph (Assumption 2),
//! and the leaders' compensation terms (Remark 3). Pure functions on nalgebra
//! matrices; no I/O.

pub mod compensation;
pub mod modes;
pub mod riccati;
pub mod scale;
pub mod stress;

pub use compensation::{Compensation, CompensationError};
pub use riccati::{observer_gain, state_feedback, RiccatiError};
pub use scale::ScaleAnalysis;
pub use stress::{StressDesign, StressError};
