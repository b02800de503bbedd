//! The operating system's side of a command: the child processes it spawns and reaps
//! (agents, host agents, external processes), and the signals it waits for.
//!
//! Why this exists: `run`, `host` and the live view all spawn children or wait for
//! Ctrl-C; one module owns both, so that every child is killed and reaped on every
//! exit path and no signal is lost between two waits.

pub mod children;
pub mod plants;
pub mod signals;

pub use signals::{shutdown_signal, Signals};
