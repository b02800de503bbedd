//! `record`: a run of affine-swarm as an MCAP file (issue 19), written with
//! Foxglove's own `mcap` crate, chunked and zstd-compressed, with a summary section
//! (statistics, chunk index, message and metadata indexes) so that readers can seek.
//!
//! # What the file holds
//!
//! | topic | schema (encoding) | messages |
//! |---|---|---|
//! | `/agent/<id>/sample` | `affine.SampleMsg.v<wire::VERSION>` (`text`: what the bytes are, pointing at `docs/wire.md`) | `bincode`: the payload exactly as it crossed the wire; channel metadata `key` (the key expression), `agent`, `wire_version`; one channel per agent and key |
//! | `/swarm/positions` | `foxglove.SceneUpdate` (`jsonschema`) | `json`: one entity `agent-<id>` per agent, a sphere at its position (leaders red, followers blue) |
//! | `/swarm/targets` | `foxglove.SceneUpdate` | `json`: entity `targets`, a translucent sphere per agent's target, on every change of targets |
//! | `/swarm/edges` | `foxglove.SceneUpdate` | `json`: entity `edges`, one line list, a segment per edge between the points given |
//! | `/swarm/events` | `affine.Event` (`jsonschema`) | `json`: `{"agent", "k", "t"}` |
//! | `/agent/<id>/state` | `affine.AgentState` (`jsonschema`, per shape of row) | `json`: `{"k", "t", "p": [..], "z"?, "y"?, the trace's names (`gamma` or `varphi`, `phi`, `d`, the plant's `theta`, `speed`), "events"}`, NaN as null |
//!
//! Positions are in one frame ([`RecordMeta::frame_id`], `swarm`); a 2-D formation
//! has z = 0. One metadata record named `affine-swarm` holds the caller's
//! [`RecordMeta::metadata`] (scenario, mode, rule, run id, …). The JSON Schemas are
//! written by hand after Foxglove's published ones, only the fields used
//! (`schemas.rs`). Log time is run time, as the caller gives it (lockstep: start +
//! k·dt; real time: the wall clock); publish time is when the sample was sent (the
//! caller's), for the other topics the log time.
//!
//! # Writing live
//!
//! ```no_run
//! # use std::collections::BTreeMap;
//! # use record::{Recording, RecordMeta, StateRow};
//! let meta = RecordMeta::new(BTreeMap::from([("run_id".to_owned(), "r1".to_owned())]));
//! let rec = Recording::create("run.mcap", meta)?; // the error names the path
//! let producer = rec.recorder(); // Clone + Send, one per thread
//! # let (payload, log_ns, publish_ns) = (vec![0u8], 0, 0);
//! producer.sample(1, "affine/r1/agent/1/sample", &payload, log_ns, publish_ns);
//! producer.positions(log_ns, &[(1, [0.0, 1.0, 0.0])]);
//! producer.event(1, 0, 0.0, log_ns);
//! let stats = rec.finish()?; // messages per topic, dropped, blocked, bytes
//! # Ok::<(), record::RecordError>(())
//! ```
//!
//! [`Recording::create`]`(path, RecordMeta) -> Result<Recording, RecordError>` opens
//! the file on the caller's thread and starts the writer thread; [`Recorder`] (also
//! reached through `Deref` on the recording) has `sample(agent, key, payload, log_ns,
//! publish_ns)`, `positions(log_ns, &[(id, [f64; 3])])`, `targets(log_ns, &[(id,
//! [f64; 3])])`, `edges(log_ns, &[(i, j)], at: &[(id, [f64; 3])])`, `event(agent, k,
//! t, log_ns)`, `state(agent, log_ns, &StateRow)`; none returns an error (the first
//! write error stops the writer and [`Recording::finish`] returns it).
//!
//! # Backpressure
//!
//! Producers copy plain data into a bounded `std::sync::mpsc::sync_channel`
//! ([`RecordOptions`]: 65 536 messages) and the writer thread serializes,
//! compresses and writes. Positions and state rows are droppable: dropped and
//! counted ([`RecordStats::dropped`]) once the bytes waiting reach 16 MiB or the
//! queue is full. Raw samples, events, targets and edges are never dropped: on a
//! full queue their producer waits for room ([`RecordStats::blocked`] counts it);
//! the queue fills only if the disk stalls. Memory is bounded by the queue, one
//! 1 MiB chunk being compressed, and the indexes (one entry per chunk).
//!
//! # After the fact, and reading back
//!
//! [`export`] writes the same topics from a finished run's traces and its swarm,
//! re-encoding the samples with wire's codec when every instant was traced (see
//! there); it writes through [`Sink`], the synchronous writer underneath.
//! [`read::McapFile`] reads a file back with the mcap crate's reader (channels,
//! schemas, counts per topic, first and last messages, metadata), for tests.
//! No tokio and no zenoh here: the coordinator feeds a recording from its own tasks.

pub mod error;
pub mod export;
pub mod meta;
pub mod read;
mod recording;
mod scene;
pub mod schemas;
mod writer;

pub use error::RecordError;
pub use meta::{Point, RecordMeta, RecordStats, StateRow};
pub use recording::{RecordOptions, Recorder, Recording};
pub use writer::Sink;
