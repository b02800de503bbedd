//! What a caller says about a recording before it starts ([`RecordMeta`]), what it
//! gets back at the end ([`RecordStats`]), the topic names and one state row
//! ([`StateRow`]).
//!
//! Why a leaf of its own: the writer, its thread, the export and the read-back tests
//! all name these types and topics; keeping them here keeps the imports one way.

use std::collections::BTreeMap;

/// A point in the swarm's frame (2-D formations have z = 0).
pub type Point = [f64; 3];

/// The topic of agent `id`'s samples as they crossed the wire.
pub fn sample_topic(id: u32) -> String {
    format!("/agent/{id}/sample")
}

/// The topic of agent `id`'s true state and adaptive parameters.
pub fn state_topic(id: u32) -> String {
    format!("/agent/{id}/state")
}

/// Every agent's position in the swarm's frame (`foxglove.SceneUpdate`, spheres).
pub const POSITIONS: &str = "/swarm/positions";
/// The target formation in force (`foxglove.SceneUpdate`, spheres).
pub const TARGETS: &str = "/swarm/targets";
/// The formation graph's edges (`foxglove.SceneUpdate`, one line list).
pub const EDGES: &str = "/swarm/edges";
/// The events: which agent, at which instant k and time t (`affine.Event`).
pub const EVENTS: &str = "/swarm/events";

/// The name of the MCAP metadata record that holds [`RecordMeta::metadata`].
pub const METADATA_NAME: &str = "affine-swarm";

/// What the caller says about the run before the first message.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordMeta {
    /// Written as one MCAP metadata record named [`METADATA_NAME`]: scenario, mode,
    /// rule, run id, whatever the caller knows (`scenario`, `mode`, `rule`, `run_id`
    /// are the keys the coordinator is expected to give).
    pub metadata: BTreeMap<String, String>,
    /// 1-based ids of the leaders (drawn in another colour than the followers).
    pub leaders: Vec<u32>,
    /// The frame every scene message is in.
    pub frame_id: String,
    /// Radius of an agent's sphere in the scene, in the formation's units.
    pub radius: f64,
}

impl RecordMeta {
    /// Metadata only: no leaders marked, frame `swarm`, spheres of radius 0.1.
    pub fn new(metadata: BTreeMap<String, String>) -> RecordMeta {
        RecordMeta {
            metadata,
            leaders: Vec::new(),
            frame_id: "swarm".to_owned(),
            radius: 0.1,
        }
    }
}

/// What a finished recording holds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecordStats {
    /// Messages written per topic.
    pub messages: BTreeMap<String, u64>,
    /// Plot and scene messages dropped because the writer fell behind (never samples
    /// or events; see the crate's backpressure policy).
    pub dropped: u64,
    /// Times a lossless message (a sample, an event, targets or edges) found the
    /// queue full and its producer waited.
    pub blocked: u64,
    /// Size of the file, bytes.
    pub bytes: u64,
    /// Chunks written (zstd-compressed).
    pub chunks: u32,
}

impl RecordStats {
    /// Messages written on `topic` (0 if none).
    pub fn count(&self, topic: &str) -> u64 {
        self.messages.get(topic).copied().unwrap_or(0)
    }

    /// Messages written on every topic.
    pub fn total(&self) -> u64 {
        self.messages.values().sum()
    }
}

/// One agent's true state and adaptive parameters at one instant, as plotted: the
/// state vector `p` (pᵢ), the observer state `z` (output-based scheme, else empty),
/// the follower's estimate `y` (else empty), and named scalars in the trace columns'
/// names — `gamma` (leaders) or `varphi`, `phi`, `d` (followers), then the plant's
/// own columns (`theta`, `speed` on the unicycle) — and the events since the
/// previous row.
#[derive(Debug, Clone, PartialEq)]
pub struct StateRow {
    pub k: u64,
    pub t: f64,
    pub p: Vec<f64>,
    pub z: Vec<f64>,
    pub y: Vec<f64>,
    pub named: Vec<(&'static str, f64)>,
    pub events: u64,
}
