//! The channel model as data: what one directed link does to the samples crossing it
//! (loss, delay, jitter), loss bursts over ranges of instants on every link, the
//! network part of an agent's slice, and what each incoming link did over a run.
//!
//! Why this exists: the model travels in every slice and the counts in every final
//! status, so its data lives with the messages; the fates it gives and the queues it
//! keeps are the control core's (`control::channel`).

use serde::{Deserialize, Serialize};

/// Largest delay + jitter in instants accepted (bounds the queues).
pub const MAX_DELAY_INSTANTS: u32 = 1_000_000;
/// Largest delay + jitter in ms accepted (one hour).
pub const MAX_DELAY_MS: f64 = 3_600_000.0;

/// What one directed link does to the samples crossing it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LinkModel {
    /// Probability in [0, 1] that a sample is lost.
    pub loss: f64,
    /// Delay in instants (simulate, lockstep): a sample broadcast at tₖ is held by the
    /// receiver from instant k + delay + jitterₖ on.
    pub delay: u32,
    /// Extra delay drawn uniformly from 0..=jitter instants, per sample.
    pub jitter: u32,
    /// Delay in ms of wall time (real time), added to the arrival.
    pub delay_ms: f64,
    /// Extra delay drawn uniformly from [0, jitter_ms) ms, per sample.
    pub jitter_ms: f64,
}

/// Why a link model is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    #[error("loss must be in [0, 1], found {0}")]
    Loss(f64),
    #[error("delay + jitter must be at most {MAX_DELAY_INSTANTS} instants, found {0}")]
    Instants(u64),
    #[error("{field} must be finite and ≥ 0, found {value}")]
    Ms { field: &'static str, value: f64 },
    #[error("delay_ms + jitter_ms must be at most {MAX_DELAY_MS} ms, found {0}")]
    MsTotal(f64),
}

impl LinkModel {
    /// A link that delivers every sample at once.
    pub const PERFECT: LinkModel = LinkModel {
        loss: 0.0,
        delay: 0,
        jitter: 0,
        delay_ms: 0.0,
        jitter_ms: 0.0,
    };

    pub fn is_perfect(&self) -> bool {
        *self == Self::PERFECT
    }

    /// Every value in range.
    pub fn check(&self) -> Result<(), ModelError> {
        if !(0.0..=1.0).contains(&self.loss) {
            return Err(ModelError::Loss(self.loss));
        }
        let instants = self.delay as u64 + self.jitter as u64;
        if instants > MAX_DELAY_INSTANTS as u64 {
            return Err(ModelError::Instants(instants));
        }
        for (field, value) in [("delay_ms", self.delay_ms), ("jitter_ms", self.jitter_ms)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ModelError::Ms { field, value });
            }
        }
        if self.delay_ms + self.jitter_ms > MAX_DELAY_MS {
            return Err(ModelError::MsTotal(self.delay_ms + self.jitter_ms));
        }
        Ok(())
    }
}

/// A loss burst: every sample broadcast at an instant in `from_instant..to_instant`
/// is, on every link, also lost with probability `loss` (on top of the link's own
/// model, drawn from the same seed: see `control::channel::fate`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Burst {
    pub from_instant: u64,
    /// Exclusive.
    pub to_instant: u64,
    /// Probability in [0, 1].
    pub loss: f64,
}

impl Burst {
    /// Whether instant `k` is inside the burst.
    pub fn contains(&self, k: u64) -> bool {
        (self.from_instant..self.to_instant).contains(&k)
    }

    /// A probability in range and a range of at least one instant.
    pub fn check(&self) -> Result<(), BurstError> {
        if !(0.0..=1.0).contains(&self.loss) {
            return Err(BurstError::Loss(self.loss));
        }
        if self.from_instant >= self.to_instant {
            return Err(BurstError::Empty {
                from: self.from_instant,
                to: self.to_instant,
            });
        }
        Ok(())
    }
}

/// Why a loss burst is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BurstError {
    #[error("loss must be in [0, 1], found {0}")]
    Loss(f64),
    #[error("from_instant {from} is not before to_instant {to}")]
    Empty { from: u64, to: u64 },
}

/// The network part of one agent's slice: the seed, the model of each incoming
/// link, aligned with the agent's neighbours, and the loss bursts (every link's).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct NetSlice {
    pub seed: u64,
    /// One model per neighbour, in neighbour order (the link neighbour → this agent).
    pub links: Vec<LinkModel>,
    /// Loss bursts on every incoming link (wire version 7 on).
    pub bursts: Vec<Burst>,
}

/// Why the network part of a slice is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetSliceError {
    #[error("{found} link models for {expected} neighbours")]
    Count { found: usize, expected: usize },
    #[error("link from neighbour #{pos}: {source}")]
    Link {
        pos: usize,
        #[source]
        source: ModelError,
    },
    #[error("loss burst #{pos}: {source}")]
    Burst {
        pos: usize,
        #[source]
        source: BurstError,
    },
}

impl NetSlice {
    /// Perfect links from `neighbours` neighbours.
    pub fn perfect(neighbours: usize) -> NetSlice {
        NetSlice {
            seed: 0,
            links: vec![LinkModel::PERFECT; neighbours],
            bursts: Vec::new(),
        }
    }

    /// Every link model in range, and one per neighbour.
    pub fn check(&self, neighbours: usize) -> Result<(), NetSliceError> {
        if self.links.len() != neighbours {
            return Err(NetSliceError::Count {
                found: self.links.len(),
                expected: neighbours,
            });
        }
        for (pos, l) in self.links.iter().enumerate() {
            l.check()
                .map_err(|source| NetSliceError::Link { pos, source })?;
        }
        for (pos, b) in self.bursts.iter().enumerate() {
            b.check()
                .map_err(|source| NetSliceError::Burst { pos, source })?;
        }
        Ok(())
    }
}

/// What one incoming link did over a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct LinkStats {
    /// 1-based id of the sender.
    pub from: u32,
    /// Samples held by the receiver (delayed ones included).
    pub delivered: u64,
    /// Samples lost by the model.
    pub dropped: u64,
    /// Samples delayed by at least one instant (or 1 ns in real time).
    pub delayed: u64,
    /// Samples that arrived after a newer one from the same sender was held.
    pub superseded: u64,
    /// Delayed samples still on their way when the run ended.
    pub in_flight: u64,
}
