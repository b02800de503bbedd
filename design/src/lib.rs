//! `design`: everything decided before a run — the scenario file read and validated
//! into a [`Swarm`], the paper's design numerics, the generator of large formations,
//! and the slices and schedule the control core runs.
//!
//! `config` validates a scenario once (errors name the field); `riccati` (Theorems 1
//! and 3), `compensation` (Remark 3), `stress` (Ω: Assumption 2, by the SDP, local
//! or conditioned methods, and its sparse checks), `scale` (the admissible scale of Ω
//! for the Euler step) and `modes` (the slowest mode, hops to the leaders) are the
//! design; `generate` writes scenario files for large formations; `slices` turns a
//! swarm into what each agent runs (`wire::AgentSlice`) and a plan into the leaders'
//! schedule, for the agent processes and for `control::Reference` alike. Sans-IO: no
//! tokio, no zenoh, no clock; the scenario file is the only input.

pub mod compensation;
pub mod config;
pub mod generate;
pub mod modes;
pub mod riccati;
pub mod scale;
pub mod slices;
pub mod stress;

pub use compensation::{Compensation, CompensationError};
pub use config::{ConfigError, Plan, Swarm};
pub use riccati::{observer_gain, state_feedback, RiccatiError};
pub use scale::ScaleAnalysis;
pub use slices::{reference, schedule, slice_of, slices, trace_meta, TargetError};
pub use stress::{StressDesign, StressError};
