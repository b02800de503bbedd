//! The channel model: what the network does to a sample between its sender and one
//! receiver — loss, delay and jitter — seeded and reproducible.
//!
//! Why this lives in the sans-IO core: the model is applied where a sample is
//! received, by the receiving [`crate::node::Node`], so the in-process reference and
//! the agent process (fed by real Zenoh traffic) apply the very same fates and
//! lockstep still equals `simulate` to the bit with faults on.
//!
//! A fate is a pure function of (seed, receiver, sender, instant of the broadcast):
//! no random state is carried, so the order in which samples arrive, a restart or
//! the mode of the run cannot change it. Delay and jitter are counted in instants for
//! the instant-driven modes (simulate, lockstep) and in milliseconds for real time.
//! The initial broadcast at t₀ is part of the set-up and never subject to the model.

mod fate;
mod inbound;

pub use fate::{fate, Fate};
pub use inbound::{Inbound, Slot};

#[cfg(test)]
mod tests;
