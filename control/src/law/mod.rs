//! The control law: one agent's dynamics, controller, adaptive laws and triggering
//! function, advanced one instant at a time.
//!
//! No clock, no async, no network: the caller passes the time, the agent's own last
//! broadcast sample and its neighbours' last samples (in ascending neighbour id, the
//! order of `Swarm::neighbours`). The in-process simulator and the agent process
//! call exactly these functions, so both give the same bits.
//!
//! One instant tₖ, as every mode of the project runs it:
//! 1. [`Agent::fires`]: the agent's triggering rule ([`trigger`]), by default the
//!    paper's `trigger_value > 0` with the samples broadcast before tₖ, is an event;
//! 2. on an event, [`Agent::sample`] is the new broadcast;
//! 3. [`Agent::advance`] with the samples including those of tₖ: one forward-Euler
//!    step of every state of the agent, the true state pᵢ through its plant
//!    (`crate::plant`: linear (1), or the unicycle (56) in its own coordinates).

mod agent;
mod finite;
mod follower;
mod leader;
mod spec;

pub use agent::{Agent, AgentState};
pub use finite::{Diverged, Quantity};
pub use follower::FollowerState;
pub use leader::LeaderState;
pub use spec::{AgentSpec, Neighbour, Sample};
