//! One agent's incoming links under the channel model: which samples it holds, when,
//! and the count of what each link delivered, dropped, delayed or superseded.
//!
//! A sample is held only if it is newer than the one held from the same neighbour: a
//! delayed sample overtaken by a later one (jitter reorders) is superseded, not held,
//! so the zero-order hold never steps back in time.

use wire::link::{Burst, LinkModel, LinkStats, NetSlice};

use super::fate::{fate, Fate};
use crate::law::Sample;

/// A sample's place in its sender's sequence: (instant, is_event); the initial
/// broadcast sorts before an event at instant 0.
pub type Slot = (u64, bool);

#[derive(Debug, Clone)]
struct Link {
    model: LinkModel,
    stats: LinkStats,
    /// Delayed samples: (due, slot, sample); `due` in instants or ns, as offered.
    queue: Vec<(u64, Slot, Sample)>,
    /// Slot of the newest sample held.
    newest: Option<Slot>,
}

/// The incoming links of one agent, in neighbour order.
#[derive(Debug, Clone)]
pub struct Inbound {
    seed: u64,
    /// 1-based id of the receiving agent.
    to: u32,
    links: Vec<Link>,
    /// The run's loss bursts (every link's).
    bursts: Vec<Burst>,
    /// Whether every link is perfect and there is no burst (the fast path: hold at
    /// once, count only).
    perfect: bool,
}

impl Inbound {
    /// The links of agent `to` from the neighbours `from` (1-based, neighbour order)
    /// under `net` (checked: one model per neighbour).
    pub fn new(to: u32, from: &[u32], net: &NetSlice) -> Inbound {
        let links: Vec<Link> = from
            .iter()
            .enumerate()
            .map(|(pos, &id)| Link {
                model: net.links.get(pos).copied().unwrap_or_default(),
                stats: LinkStats {
                    from: id,
                    ..LinkStats::default()
                },
                queue: Vec::new(),
                newest: None,
            })
            .collect();
        Inbound {
            seed: net.seed,
            to,
            perfect: net.bursts.is_empty() && links.iter().all(|l| l.model.is_perfect()),
            links,
            bursts: net.bursts.clone(),
        }
    }

    /// Notes that neighbour `pos`'s sample of `slot` is held outside the model (the
    /// initial broadcast, or a restarted agent's resume point): older ones that
    /// arrive later are superseded.
    pub fn note_held(&mut self, pos: usize, slot: Slot) {
        if let Some(l) = self.links.get_mut(pos) {
            l.newest = l.newest.max(Some(slot));
        }
    }

    /// Neighbour `pos`'s event broadcast at instant `k`, arriving at `now` (an instant
    /// in the instant-driven modes, a time in ns in real time; `real_time` says which
    /// delay applies). Returns the sample if it is to be held now.
    pub fn offer(
        &mut self,
        pos: usize,
        k: u64,
        sample: Sample,
        now: u64,
        real_time: bool,
    ) -> Option<Sample> {
        let (seed, to) = (self.seed, self.to);
        let l = self.links.get_mut(pos)?;
        let slot = (k, true);
        let delay = match fate(&l.model, &self.bursts, seed, to, l.stats.from, k) {
            Fate::Lost => {
                l.stats.dropped += 1;
                return None;
            }
            Fate::Delivered { instants, ns } => {
                if real_time {
                    ns
                } else {
                    instants
                }
            }
        };
        if delay == 0 {
            return l.take(slot, sample);
        }
        l.stats.delayed += 1;
        l.queue.push((now.saturating_add(delay), slot, sample));
        None
    }

    /// Moves every delayed sample due by `now` (same unit as offered) into `out`, as
    /// (position, sample) to be held in that order; superseded ones are counted and
    /// left out.
    pub fn due(&mut self, now: u64, out: &mut Vec<(usize, Sample)>) {
        if self.perfect {
            return;
        }
        for (pos, l) in self.links.iter_mut().enumerate() {
            if l.queue.iter().all(|(due, _, _)| *due > now) {
                continue;
            }
            let mut ready: Vec<(u64, Slot, Sample)> = Vec::new();
            let mut i = 0;
            while i < l.queue.len() {
                if l.queue[i].0 <= now {
                    ready.push(l.queue.swap_remove(i));
                } else {
                    i += 1;
                }
            }
            ready.sort_by_key(|&(due, slot, _)| (due, slot));
            for (_, slot, sample) in ready {
                if let Some(s) = l.take(slot, sample) {
                    out.push((pos, s));
                }
            }
        }
    }

    /// What every link did so far, in neighbour order.
    pub fn stats(&self) -> Vec<LinkStats> {
        self.links
            .iter()
            .map(|l| LinkStats {
                in_flight: l.queue.len() as u64,
                ..l.stats
            })
            .collect()
    }
}

impl Link {
    /// The sample of `slot`, counted delivered if newer than the one held.
    fn take(&mut self, slot: Slot, sample: Sample) -> Option<Sample> {
        if self.newest.is_some_and(|n| n >= slot) {
            self.stats.superseded += 1;
            return None;
        }
        self.newest = Some(slot);
        self.stats.delivered += 1;
        Some(sample)
    }
}
