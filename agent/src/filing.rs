//! Neighbours' samples, validated and filed by instant.
//!
//! Shared by the async mailbox (set-up, real-time) and the lockstep state machine
//! that runs inside the Zenoh callbacks, so that both apply the very same checks:
//! first the gate of [`crate::members`] (only the neighbour's own session, and only
//! newer samples; rejections counted apart), then `wire::decode_sample` (length,
//! version, finiteness, trailing bytes), the sender id matching the key, no initial
//! sample past instant 0, no duplicate. Nothing orders a
//! neighbour's sample against the coordinator's messages, so a sample of instant k may
//! arrive before the agent has even decided k: it waits here. A malformed sample is
//! dropped with a warning and counted, never acted on.

use std::collections::btree_map::Entry;
use std::collections::BTreeMap;

use control::Sample;
use wire::members::SourceId;

use crate::members::MemberGate;
use crate::plant::PlantInbox;

/// A filed sample's slot: the initial broadcast sorts before an event at instant 0
/// (the channel model's own ordering).
pub(crate) use control::channel::Slot;

/// The samples received and not yet used, with the drop count and latencies.
#[derive(Default)]
pub(crate) struct Filer {
    /// 1-based ids of the neighbours, in neighbour order.
    ids: Vec<usize>,
    d: usize,
    m: usize,
    /// Samples received and not yet used, per neighbour, by (instant, is_event), with
    /// their arrival time (Unix ns).
    pending: Vec<BTreeMap<Slot, (Sample, u64)>>,
    /// Samples dropped as malformed, misattributed or duplicated.
    pub dropped: u64,
    /// Publish-to-receive latency of every valid sample of the run; initial samples
    /// (the `Init` handshake, before the clock starts) are not counted.
    pub latencies: control::stats::Latencies,
    /// The same, per neighbour (neighbour order), an even spread of at most
    /// `wire::LATENCY_KEEP`.
    pub by_sender: Vec<Spread>,
    /// Who may speak; what was rejected.
    pub members: MemberGate,
    /// The external plant's measurements (`None` for a plant simulated here).
    pub plant: Option<PlantInbox>,
}

impl Filer {
    /// `coordinator`: the coordinator's session (control messages only from it).
    pub fn new(ids: Vec<usize>, d: usize, m: usize, coordinator: SourceId) -> Filer {
        let k = ids.len();
        Filer {
            members: MemberGate::new(coordinator, ids.clone()),
            ids,
            d,
            m,
            pending: vec![BTreeMap::new(); k],
            dropped: 0,
            latencies: control::stats::Latencies::new(),
            by_sender: vec![Spread::default(); k],
            plant: None,
        }
    }

    /// Validates and holds an external plant's measurement (ignored without one).
    pub fn file_measurement(&mut self, bytes: &[u8], source: Option<SourceId>) {
        if let Some(p) = &mut self.plant {
            p.file(bytes, source);
        }
    }

    /// 1-based ids of the neighbours, in neighbour order.
    pub fn ids(&self) -> &[usize] {
        &self.ids
    }

    /// Validates and files `bytes` received on neighbour `pos`'s sample key from the
    /// session `source`.
    pub fn file(&mut self, pos: usize, bytes: &[u8], recv_ns: u64, source: Option<SourceId>) {
        let Some(&expected) = self.ids.get(pos) else {
            return;
        };
        if !self.members.sample_source(pos, source) {
            return;
        }
        let msg = match wire::decode_sample(bytes, self.d, self.m) {
            Ok(msg) => msg,
            Err(e) => {
                self.dropped += 1;
                tracing::warn!(neighbour = expected, "dropped a malformed sample: {e}");
                return;
            }
        };
        if msg.agent as usize != expected {
            self.dropped += 1;
            tracing::warn!(
                neighbour = expected,
                "dropped a sample claiming to be from agent {}",
                msg.agent
            );
            return;
        }
        if msg.initial && msg.instant != 0 {
            self.dropped += 1;
            tracing::warn!(
                neighbour = expected,
                "dropped an initial sample at instant {}",
                msg.instant
            );
            return;
        }
        if !self.members.sample_fresh(pos, &msg) {
            return;
        }
        // The run's samples only: the initial ones are the `Init` handshake, all
        // sent at once before the clock starts (see `latencies`).
        if !msg.initial {
            let latency_ns = recv_ns.saturating_sub(msg.sent_unix_ns);
            self.latencies.record_ns(latency_ns);
            if let Some(spread) = self.by_sender.get_mut(pos) {
                spread.push(latency_ns);
            }
        }
        let slot = (msg.instant, !msg.initial);
        let sample = control::slice::sample(&msg);
        if let Some(p) = self.pending.get_mut(pos) {
            match p.entry(slot) {
                Entry::Vacant(v) => {
                    v.insert((sample, recv_ns));
                }
                Entry::Occupied(_) => {
                    self.dropped += 1;
                    tracing::warn!(
                        neighbour = expected,
                        "dropped a duplicate sample of instant {}",
                        slot.0
                    );
                }
            }
        }
    }

    /// Every neighbour's latencies, for the final status (real time).
    pub fn latency_from(&self) -> Vec<wire::SenderLatency> {
        self.ids
            .iter()
            .zip(&self.by_sender)
            .map(|(&id, s)| wire::SenderLatency {
                from: id as u32,
                count: s.count,
                us: s.kept_us.clone(),
            })
            .collect()
    }

    /// Whether neighbour `pos`'s sample of `slot` is filed.
    pub fn has(&self, pos: usize, slot: Slot) -> bool {
        self.pending.get(pos).is_some_and(|p| p.contains_key(&slot))
    }

    /// Takes neighbour `pos`'s sample of `slot`, dropping older ones.
    pub fn take(&mut self, pos: usize, slot: Slot) -> Option<Sample> {
        let p = self.pending.get_mut(pos)?;
        let s = p.remove(&slot).map(|(s, _)| s);
        // Older slots sort first: pop them without rebuilding the map.
        while p.first_key_value().is_some_and(|(k, _)| *k < slot) {
            p.pop_first();
        }
        s
    }

    /// Takes every sample of neighbour `pos`, oldest first, with its arrival time
    /// (real time: the channel model decides what is held, and when).
    pub fn take_all(&mut self, pos: usize) -> Vec<(Slot, u64, Sample)> {
        match self.pending.get_mut(pos) {
            Some(p) => std::mem::take(p)
                .into_iter()
                .map(|(slot, (s, recv_ns))| (slot, recv_ns, s))
                .collect(),
            None => Vec::new(),
        }
    }

    /// "agent 4's sample of instant 3, agent 7's initial sample" for the slots of
    /// `need` not filed yet.
    pub fn describe_missing(&self, need: &[(usize, Slot)]) -> String {
        let missing: Vec<String> = need
            .iter()
            .filter(|&&(pos, slot)| !self.has(pos, slot))
            .map(|&(pos, (k, ev))| {
                let id = self.ids.get(pos).copied().unwrap_or(0);
                if ev {
                    format!("agent {id}'s sample of instant {k}")
                } else {
                    format!("agent {id}'s initial sample")
                }
            })
            .collect();
        missing.join(", ")
    }
}

/// At most `wire::LATENCY_KEEP` values spread evenly over a stream of any length:
/// every `stride`-th is kept, and when the buffer is full every other one is dropped
/// and the stride doubles.
#[derive(Debug, Clone)]
pub(crate) struct Spread {
    pub count: u64,
    stride: u64,
    kept_us: Vec<u32>,
}

impl Default for Spread {
    fn default() -> Self {
        Spread {
            count: 0,
            stride: 1,
            kept_us: Vec::new(),
        }
    }
}

impl Spread {
    pub fn push(&mut self, ns: u64) {
        if self.count.is_multiple_of(self.stride) {
            if self.kept_us.len() == wire::LATENCY_KEEP {
                let mut k = 0;
                self.kept_us.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.stride *= 2;
            }
            if self.count.is_multiple_of(self.stride) {
                self.kept_us
                    .push(u32::try_from(ns / 1000).unwrap_or(u32::MAX));
            }
        }
        self.count += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::Spread;

    #[test]
    fn spread_stays_bounded_and_even() {
        let mut s = Spread::default();
        for i in 0..10_000u64 {
            s.push(i * 1000);
        }
        assert_eq!(s.count, 10_000);
        assert!(s.kept_us.len() <= wire::LATENCY_KEEP);
        assert!(s.kept_us.len() > wire::LATENCY_KEEP / 2);
        // Evenly spread: consecutive kept values one stride apart.
        let gaps: Vec<u32> = s.kept_us.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(gaps.iter().all(|&g| g == gaps[0]), "{gaps:?}");
        assert_eq!(s.kept_us[0], 0);
    }
}
