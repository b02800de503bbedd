//! Reading a recording back with the mcap crate's reader, for tests and tools: the
//! summary (statistics, chunk index), channels and their schemas, the metadata
//! records, messages per topic, the first and last message of a topic.
//!
//! Why this exists: the tests of this crate and of its callers check what a file
//! holds through Foxglove's own reader, not through the writer's idea of it. The
//! file is read whole into memory: fine for tests, not for a 10 GB recording.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mcap::records::Statistics;

use crate::error::RecordError;

/// A channel as the file declares it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    pub id: u16,
    pub topic: String,
    pub message_encoding: String,
    pub metadata: BTreeMap<String, String>,
    /// The schema's name and encoding (`None`: a channel without schema).
    pub schema: Option<(String, String)>,
    /// The schema's data.
    pub schema_data: Vec<u8>,
}

/// A metadata record: its name and its key-value pairs.
pub type MetadataRecord = (String, BTreeMap<String, String>);

/// One message, copied out of the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OwnedMessage {
    pub topic: String,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

impl OwnedMessage {
    /// The payload as JSON (the decoded channels).
    pub fn json(&self) -> serde_json::Result<serde_json::Value> {
        serde_json::from_slice(&self.data)
    }
}

/// A recording read into memory, with its summary section.
pub struct McapFile {
    path: PathBuf,
    bytes: Vec<u8>,
    summary: mcap::Summary,
}

impl McapFile {
    /// Reads `path` and its summary section (an error if it has none).
    pub fn open(path: impl AsRef<Path>) -> Result<McapFile, RecordError> {
        let path = path.as_ref().to_owned();
        let bytes = std::fs::read(&path).map_err(|source| RecordError::Io {
            path: path.clone(),
            source,
        })?;
        let summary = mcap::Summary::read(&bytes)
            .map_err(|source| RecordError::Mcap {
                path: path.clone(),
                source,
            })?
            .ok_or_else(|| RecordError::Format {
                path: path.clone(),
                message: "no summary section".to_owned(),
            })?;
        Ok(McapFile {
            path,
            bytes,
            summary,
        })
    }

    fn mcap_err(&self, source: mcap::McapError) -> RecordError {
        RecordError::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    /// The summary section as the mcap crate reads it.
    pub fn summary(&self) -> &mcap::Summary {
        &self.summary
    }

    /// The statistics record of the summary.
    pub fn statistics(&self) -> Option<&Statistics> {
        self.summary.stats.as_ref()
    }

    /// Every channel, by id.
    pub fn channels(&self) -> Vec<ChannelInfo> {
        let mut out: Vec<ChannelInfo> = self
            .summary
            .channels
            .values()
            .map(|c| ChannelInfo {
                id: c.id,
                topic: c.topic.clone(),
                message_encoding: c.message_encoding.clone(),
                metadata: c.metadata.clone(),
                schema: c
                    .schema
                    .as_ref()
                    .map(|s| (s.name.clone(), s.encoding.clone())),
                schema_data: c
                    .schema
                    .as_ref()
                    .map(|s| s.data.to_vec())
                    .unwrap_or_default(),
            })
            .collect();
        out.sort_by_key(|c| c.id);
        out
    }

    /// The channels of `topic`.
    pub fn channels_of(&self, topic: &str) -> Vec<ChannelInfo> {
        self.channels()
            .into_iter()
            .filter(|c| c.topic == topic)
            .collect()
    }

    /// Messages per topic, from the statistics record (what a seeking reader sees).
    pub fn counts_from_statistics(&self) -> BTreeMap<String, u64> {
        let mut out = BTreeMap::new();
        if let Some(stats) = &self.summary.stats {
            for (id, n) in &stats.channel_message_counts {
                if let Some(c) = self.summary.channels.get(id) {
                    *out.entry(c.topic.clone()).or_insert(0) += n;
                }
            }
        }
        out
    }

    /// Messages per topic, counted by reading every message.
    pub fn counts(&self) -> Result<BTreeMap<String, u64>, RecordError> {
        let mut out = BTreeMap::new();
        for m in mcap::MessageStream::new(&self.bytes).map_err(|e| self.mcap_err(e))? {
            let m = m.map_err(|e| self.mcap_err(e))?;
            *out.entry(m.channel.topic.clone()).or_insert(0) += 1;
        }
        Ok(out)
    }

    /// Every message of `topic`, in file order.
    pub fn messages(&self, topic: &str) -> Result<Vec<OwnedMessage>, RecordError> {
        let mut out = Vec::new();
        for m in mcap::MessageStream::new(&self.bytes).map_err(|e| self.mcap_err(e))? {
            let m = m.map_err(|e| self.mcap_err(e))?;
            if m.channel.topic == topic {
                out.push(OwnedMessage {
                    topic: m.channel.topic.clone(),
                    sequence: m.sequence,
                    log_time: m.log_time,
                    publish_time: m.publish_time,
                    data: m.data.into_owned(),
                });
            }
        }
        Ok(out)
    }

    /// The first and the last message of `topic` (by reading the file once).
    pub fn first_last(
        &self,
        topic: &str,
    ) -> Result<Option<(OwnedMessage, OwnedMessage)>, RecordError> {
        let mut first = None;
        let mut last = None;
        for m in mcap::MessageStream::new(&self.bytes).map_err(|e| self.mcap_err(e))? {
            let m = m.map_err(|e| self.mcap_err(e))?;
            if m.channel.topic != topic {
                continue;
            }
            let owned = OwnedMessage {
                topic: m.channel.topic.clone(),
                sequence: m.sequence,
                log_time: m.log_time,
                publish_time: m.publish_time,
                data: m.data.into_owned(),
            };
            if first.is_none() {
                first = Some(owned.clone());
            }
            last = Some(owned);
        }
        Ok(first.zip(last))
    }

    /// The metadata records: name and key-value pairs, read through the summary's
    /// metadata index.
    pub fn metadata(&self) -> Result<Vec<MetadataRecord>, RecordError> {
        self.summary
            .metadata_indexes
            .iter()
            .map(|ix| {
                mcap::read::metadata(&self.bytes, ix)
                    .map(|m| (m.name, m.metadata))
                    .map_err(|e| self.mcap_err(e))
            })
            .collect()
    }
}
