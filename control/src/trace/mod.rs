//! Per-step traces: what every agent's states were at every instant.
//!
//! One trace per agent, recorded by whoever runs that agent (the reference for all of
//! them, an agent process for itself): `meta.rs` the shape of a row, `series.rs` the
//! in-memory series the figures read, `write.rs` the streamed CSV and the decimated
//! recorder. Columns of an agent's CSV: `k, t, p0..p{d-1}, z0.., y0.., gamma |
//! varphi, phi, d, [the plant's own columns,] event`; `z` only in the output-based
//! scheme, `y` only for followers, the plant's columns (a unicycle's heading `theta`
//! and speed `speed`) only if it has some; `event` is the number of events since the
//! previous row (0 or 1 when every instant is recorded). The swarm CSV puts every
//! agent's columns side by side, prefixed `a<id>.`.

mod meta;
mod series;
mod write;

pub use meta::TraceMeta;
pub use series::AgentTrace;
pub use write::{AgentCsv, Recorder, SwarmCsv, TraceError, FIGURE_ROWS};
