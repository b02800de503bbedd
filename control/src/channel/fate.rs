//! The fate of one sample under a link's model: lost, or delivered after a delay.
//!
//! A fate is a pure function of (seed, receiver, sender, instant of the broadcast):
//! no random state is carried, so the order in which samples arrive, a restart or
//! the mode of the run cannot change it.
//!
//! A loss burst (`wire::link::Burst`) adds a second draw, from the same hash under
//! another salt, for the instants inside it: outside every burst a fate is exactly
//! what it was without bursts; inside one of probability p, a sample the link's own
//! model delivers is lost with probability p (every sample when p = 1).

use wire::link::{Burst, LinkModel};

/// The fate of the sample that agent `from` broadcast at instant `k`, received by
/// agent `to` (1-based ids), under seed `seed`, the link's `model` and the loss
/// `bursts` of the run.
pub fn fate(model: &LinkModel, bursts: &[Burst], seed: u64, to: u32, from: u32, k: u64) -> Fate {
    let burst = burst_loss(bursts, k);
    if model.is_perfect() && burst.is_none() {
        return Fate::Delivered { instants: 0, ns: 0 };
    }
    let h = mix(seed ^ mix(((to as u64) << 32) | from as u64) ^ mix(k.wrapping_add(GOLDEN)));
    if unit(h) < model.loss {
        return Fate::Lost;
    }
    if burst.is_some_and(|p| unit(mix(h ^ BURST_SALT)) < p) {
        return Fate::Lost;
    }
    let u = unit(mix(h));
    let extra = if model.jitter == 0 {
        0
    } else {
        // ⌊u·(jitter+1)⌋ is uniform on 0..=jitter (u < 1).
        ((u * (model.jitter as f64 + 1.0)) as u64).min(model.jitter as u64)
    };
    let ms = model.delay_ms + u * model.jitter_ms;
    Fate::Delivered {
        instants: model.delay as u64 + extra,
        ns: (ms * 1e6) as u64,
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

/// The largest loss probability of the bursts containing instant `k`, if any does.
fn burst_loss(bursts: &[Burst], k: u64) -> Option<f64> {
    bursts
        .iter()
        .filter(|b| b.contains(k))
        .map(|b| b.loss)
        .reduce(f64::max)
}

const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;
/// Salt of a burst's draw: independent of the link's own loss and delay draws.
const BURST_SALT: u64 = 0xB0B5_7A11_5EED_0001;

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
