//! The MCAP file itself, written synchronously: schemas and channels, one message at
//! a time, the metadata record, and the summary at the end.
//!
//! Why apart from the thread (`recording.rs`): the export of a finished run writes
//! straight through this, with nothing to drop; the live recording feeds it from its
//! queue on a thread of its own. Chunked and zstd-compressed by the mcap crate
//! (1 MiB chunks, single-threaded zstd), with message indexes, a chunk index and
//! statistics in the summary section so that readers can seek.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};

use crate::error::RecordError;
use crate::meta::{self, Point, RecordMeta, RecordStats, StateRow};
use crate::{scene, schemas};

/// Uncompressed bytes of a chunk before it is compressed and written.
const CHUNK_BYTES: u64 = 1 << 20;

/// An open MCAP file and the channels declared in it so far.
pub struct Sink {
    path: PathBuf,
    w: mcap::Writer<BufWriter<File>>,
    meta: RecordMeta,
    leaders: HashSet<u32>,
    sample_schema: u16,
    state_schemas: HashMap<Vec<u8>, u16>,
    /// Per agent: its sample channels by key expression.
    samples: HashMap<u32, Vec<(String, u16)>>,
    states: HashMap<u32, u16>,
    positions: u16,
    targets: u16,
    edges: u16,
    events: u16,
    /// Per channel: its topic and messages written so far.
    channels: HashMap<u16, (String, u64)>,
}

impl Sink {
    /// Creates (truncates) `path`, declares the scene and event channels and writes
    /// the metadata record.
    pub fn create(path: &Path, meta: RecordMeta) -> Result<Sink, RecordError> {
        let file = File::create(path).map_err(|source| RecordError::Io {
            path: path.to_owned(),
            source,
        })?;
        let mcap_err = |source| RecordError::Mcap {
            path: path.to_owned(),
            source,
        };
        let w = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .compression_threads(0)
            .chunk_size(Some(CHUNK_BYTES))
            .profile("")
            .create(BufWriter::new(file))
            .map_err(mcap_err)?;
        let mut sink = Sink {
            path: path.to_owned(),
            w,
            leaders: meta.leaders.iter().copied().collect(),
            meta,
            sample_schema: 0,
            state_schemas: HashMap::new(),
            samples: HashMap::new(),
            states: HashMap::new(),
            positions: 0,
            targets: 0,
            edges: 0,
            events: 0,
            channels: HashMap::new(),
        };
        sink.declare().map_err(mcap_err)?;
        Ok(sink)
    }

    fn declare(&mut self) -> Result<(), mcap::McapError> {
        self.sample_schema = self.w.add_schema(
            &schemas::sample_schema_name(),
            schemas::TEXT,
            &schemas::sample_schema_text(),
        )?;
        let scene = self.w.add_schema(
            schemas::SCENE_UPDATE,
            schemas::JSONSCHEMA,
            &schemas::scene_update(),
        )?;
        let event = self
            .w
            .add_schema(schemas::EVENT, schemas::JSONSCHEMA, &schemas::event())?;
        self.positions = self.channel(scene, meta::POSITIONS, schemas::JSON, &BTreeMap::new())?;
        self.targets = self.channel(scene, meta::TARGETS, schemas::JSON, &BTreeMap::new())?;
        self.edges = self.channel(scene, meta::EDGES, schemas::JSON, &BTreeMap::new())?;
        self.events = self.channel(event, meta::EVENTS, schemas::JSON, &BTreeMap::new())?;
        self.w.write_metadata(&Metadata {
            name: meta::METADATA_NAME.to_owned(),
            metadata: self.meta.metadata.clone(),
        })
    }

    fn channel(
        &mut self,
        schema: u16,
        topic: &str,
        encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<u16, mcap::McapError> {
        let id = self.w.add_channel(schema, topic, encoding, metadata)?;
        self.channels.entry(id).or_insert((topic.to_owned(), 0));
        Ok(id)
    }

    fn mcap_err(&self, source: mcap::McapError) -> RecordError {
        RecordError::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    fn json_err(&self, topic: &str, source: serde_json::Error) -> RecordError {
        RecordError::Json {
            path: self.path.clone(),
            topic: topic.to_owned(),
            source,
        }
    }

    fn write(
        &mut self,
        channel: u16,
        log_ns: u64,
        publish_ns: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        // Sequence numbers count a channel's messages from 1 (wrapping past u32).
        let sequence = match self.channels.get_mut(&channel) {
            Some((_, n)) => {
                *n += 1;
                *n as u32
            }
            None => 0,
        };
        let header = MessageHeader {
            channel_id: channel,
            sequence,
            log_time: log_ns,
            publish_time: publish_ns,
        };
        self.w
            .write_to_known_channel(&header, data)
            .map_err(|e| self.mcap_err(e))
    }

    /// A sample's payload exactly as it crossed the wire, on `/agent/<agent>/sample`
    /// (one channel per agent and key expression, the key in its metadata).
    pub fn sample(
        &mut self,
        agent: u32,
        key: &str,
        payload: &[u8],
        log_ns: u64,
        publish_ns: u64,
    ) -> Result<(), RecordError> {
        let known = self
            .samples
            .get(&agent)
            .and_then(|v| v.iter().find(|(k, _)| k == key))
            .map(|&(_, c)| c);
        let channel = match known {
            Some(c) => c,
            None => {
                let metadata = BTreeMap::from([
                    ("key".to_owned(), key.to_owned()),
                    ("agent".to_owned(), agent.to_string()),
                    ("wire_version".to_owned(), wire::VERSION.to_string()),
                ]);
                let topic = meta::sample_topic(agent);
                let c = self
                    .channel(self.sample_schema, &topic, schemas::BINCODE, &metadata)
                    .map_err(|e| self.mcap_err(e))?;
                self.samples
                    .entry(agent)
                    .or_default()
                    .push((key.to_owned(), c));
                c
            }
        };
        self.write(channel, log_ns, publish_ns, payload)
    }

    /// Every agent's position, on `/swarm/positions`.
    pub fn positions(&mut self, log_ns: u64, points: &[(u32, Point)]) -> Result<(), RecordError> {
        let leaders = &self.leaders;
        let color = |id| {
            if leaders.contains(&id) {
                scene::LEADER
            } else {
                scene::FOLLOWER
            }
        };
        let m = &self.meta;
        let data = scene::positions(log_ns, &m.frame_id, m.radius, points, color)
            .map_err(|e| self.json_err(meta::POSITIONS, e))?;
        self.write(self.positions, log_ns, log_ns, &data)
    }

    /// The target formation in force, on `/swarm/targets`.
    pub fn targets(&mut self, log_ns: u64, points: &[(u32, Point)]) -> Result<(), RecordError> {
        let m = &self.meta;
        let data = scene::targets(log_ns, &m.frame_id, m.radius, points)
            .map_err(|e| self.json_err(meta::TARGETS, e))?;
        self.write(self.targets, log_ns, log_ns, &data)
    }

    /// The graph's edges drawn between the points `at`, on `/swarm/edges`.
    pub fn edges(
        &mut self,
        log_ns: u64,
        edges: &[(u32, u32)],
        at: &[(u32, Point)],
    ) -> Result<(), RecordError> {
        let m = &self.meta;
        let data = scene::edges(log_ns, &m.frame_id, m.radius / 4.0, edges, at)
            .map_err(|e| self.json_err(meta::EDGES, e))?;
        self.write(self.edges, log_ns, log_ns, &data)
    }

    /// Agent `agent`'s event at instant `k`, time `t`, on `/swarm/events`.
    pub fn event(&mut self, agent: u32, k: u64, t: f64, log_ns: u64) -> Result<(), RecordError> {
        let data = scene::event(agent, k, t).map_err(|e| self.json_err(meta::EVENTS, e))?;
        self.write(self.events, log_ns, log_ns, &data)
    }

    /// Agent `agent`'s state row, on `/agent/<agent>/state` (its schema made from the
    /// first row's shape).
    pub fn state(&mut self, agent: u32, log_ns: u64, row: &StateRow) -> Result<(), RecordError> {
        let channel = match self.states.get(&agent) {
            Some(&c) => c,
            None => {
                let topic = meta::state_topic(agent);
                let schema_data = schemas::agent_state(row);
                let schema = match self.state_schemas.get(&schema_data) {
                    Some(&s) => s,
                    None => {
                        let s = self
                            .w
                            .add_schema(schemas::AGENT_STATE, schemas::JSONSCHEMA, &schema_data)
                            .map_err(|e| self.mcap_err(e))?;
                        self.state_schemas.insert(schema_data, s);
                        s
                    }
                };
                let metadata = BTreeMap::from([("agent".to_owned(), agent.to_string())]);
                let c = self
                    .channel(schema, &topic, schemas::JSON, &metadata)
                    .map_err(|e| self.mcap_err(e))?;
                self.states.insert(agent, c);
                c
            }
        };
        let topic_err = |e| self.json_err(&meta::state_topic(agent), e);
        let data = scene::state(row).map_err(topic_err)?;
        self.write(channel, log_ns, log_ns, &data)
    }

    /// Writes the last chunk and the summary section (statistics, chunk index), then
    /// flushes the file; `dropped` and `blocked` are the queue's counts.
    pub fn finish(mut self, dropped: u64, blocked: u64) -> Result<RecordStats, RecordError> {
        let summary = self.w.finish().map_err(|e| self.mcap_err(e))?;
        let mut messages = BTreeMap::new();
        for (topic, n) in self.channels.values().filter(|(_, n)| *n > 0) {
            *messages.entry(topic.clone()).or_insert(0) += *n;
        }
        let chunks = summary.stats.as_ref().map_or(0, |s| s.chunk_count);
        let path = self.path.clone();
        let io_err = |source| RecordError::Io {
            path: path.clone(),
            source,
        };
        let file = self
            .w
            .into_inner()
            .into_inner()
            .map_err(|e| io_err(e.into_error()))?;
        file.sync_all().map_err(io_err)?;
        let bytes = file.metadata().map_err(io_err)?.len();
        Ok(RecordStats {
            messages,
            dropped,
            blocked,
            bytes,
            chunks,
        })
    }
}
