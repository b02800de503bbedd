//! `control`: the sans-IO control core — what one agent computes, and the in-process
//! reference that steps every agent of a swarm the same way.
//!
//! No tokio, no zenoh, no clock, no scenario parsing: the caller passes slices
//! (`wire::AgentSlice`), samples and times. `law` is the paper's protocol (leaders'
//! (2)/(40), followers' (3)/(40), the triggering functions (6.x)/(42.x) and adaptive
//! laws (7.x)/(43.x)), `trigger` the triggering rules and `plant` the true plants,
//! each behind one registry; `channel` the channel model applied where a sample is
//! received; `node` one agent with the samples it holds, stepped instant by instant
//! by the agent process and by `reference` alike, so lockstep equals `simulate` to
//! the bit by construction; `trace` its rows as series and as streamed CSV.

pub mod channel;
pub mod law;
pub mod linalg;
pub mod node;
pub mod params;
pub mod plant;
pub mod reference;
pub mod slice;
pub mod stats;
pub mod trace;
pub mod trigger;

pub use law::{Agent, Diverged, Quantity, Sample};
pub use node::Node;
pub use reference::{AgentOutcome, Reference, Schedule, Segment};
