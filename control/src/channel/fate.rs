//! The fate of one sample under a link's model: lost, or delivered after a delay.
//!
//! A fate is a pure function of (seed, receiver, sender, instant of the broadcast):
//! no random state is carried, so the order in which samples arrive, a restart or
//! the mode of the run cannot change it.

use wire::link::LinkModel;

/// The fate of the sample that agent `from` broadcast at instant `k`, received by
/// agent `to` (1-based ids), under seed `seed`.
pub fn fate(model: &LinkModel, seed: u64, to: u32, from: u32, k: u64) -> Fate {
    if model.is_perfect() {
        return Fate::Delivered { instants: 0, ns: 0 };
    }
    let h = mix(seed ^ mix(((to as u64) << 32) | from as u64) ^ mix(k.wrapping_add(GOLDEN)));
    if unit(h) < model.loss {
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
