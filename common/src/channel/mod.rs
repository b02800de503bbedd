//! The channel model: what the network does to a sample between its sender and one
//! receiver — loss, delay and jitter — seeded and reproducible.
//!
//! Why this lives in the sans-IO core: the model is applied where a sample is
//! received, by the receiving [`crate::node::Node`], so the in-process reference and
//! the agent process (fed by real Zenoh traffic) apply the very same fates and
//! lockstep still equals `simulate` to the bit with faults on.
//!
//! A fate is a pure function of (seed, receiver, sender, instant of the broadcast):
//! no random state is carried, so the order in which samples arrive, a restart or
//! the mode of the run cannot change it. Delay and jitter are counted in instants for
//! the instant-driven modes (simulate, lockstep) and in milliseconds for real time.
//! The initial broadcast at t₀ is part of the set-up and never subject to the model.

mod inbound;

pub use inbound::{Inbound, LinkStats, Slot};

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

    /// The fate of the sample that agent `from` broadcast at instant `k`, received by
    /// agent `to` (1-based ids), under seed `seed`.
    pub fn fate(&self, seed: u64, to: u32, from: u32, k: u64) -> Fate {
        if self.is_perfect() {
            return Fate::Delivered { instants: 0, ns: 0 };
        }
        let h = mix(seed ^ mix(((to as u64) << 32) | from as u64) ^ mix(k.wrapping_add(GOLDEN)));
        if unit(h) < self.loss {
            return Fate::Lost;
        }
        let u = unit(mix(h));
        let extra = if self.jitter == 0 {
            0
        } else {
            // ⌊u·(jitter+1)⌋ is uniform on 0..=jitter (u < 1).
            ((u * (self.jitter as f64 + 1.0)) as u64).min(self.jitter as u64)
        };
        let ms = self.delay_ms + u * self.jitter_ms;
        Fate::Delivered {
            instants: self.delay as u64 + extra,
            ns: (ms * 1e6) as u64,
        }
    }
}

/// What the model does to one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fate {
    Lost,
    /// Delivered after `instants` (instant-driven modes) or `ns` (real time).
    Delivered {
        instants: u64,
        ns: u64,
    },
}

const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's finaliser (Steele, Lea and Flood 2014): a bijective 64-bit mix.
fn mix(x: u64) -> u64 {
    let mut z = x.wrapping_add(GOLDEN);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) from the top 53 bits.
fn unit(h: u64) -> f64 {
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The network part of one agent's slice: the seed and the model of each incoming
/// link, aligned with the agent's neighbours.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct NetSlice {
    pub seed: u64,
    /// One model per neighbour, in neighbour order (the link neighbour → this agent).
    pub links: Vec<LinkModel>,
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
}

impl NetSlice {
    /// Perfect links from `neighbours` neighbours.
    pub fn perfect(neighbours: usize) -> NetSlice {
        NetSlice {
            seed: 0,
            links: vec![LinkModel::PERFECT; neighbours],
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
        Ok(())
    }
}

#[cfg(test)]
mod tests;
