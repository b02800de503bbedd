//! `common`: the sans-IO heart of affine-swarm.
//!
//! Everything here is plain computation: the typed scenario configuration and its
//! validation, the design numerics of the paper (Riccati gains, stress matrix,
//! compensation terms), the control core that advances one agent by one instant,
//! the in-process reference simulator built on that core, the wire format and the
//! key expressions. Nothing in this crate opens a socket, reads a clock or spawns a
//! task: the agent process and the simulator run the very same code.

pub mod channel;
pub mod config;
pub mod control;
pub mod design;
pub mod keys;
pub mod members;
pub mod node;
pub mod plant;
pub mod report;
pub mod sim;
pub mod slice;
pub mod trace;
pub mod wire;
