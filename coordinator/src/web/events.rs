//! The events a live view heard, kept for a reader that takes them in batches
//! (`--foxglove`'s events channel): each event once (a repeated or stale sample is
//! no event), bounded between two reads.

/// One event heard: agent `agent` (1-based) published a sample at `instant`,
/// carrying its running count `events`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EventSeen {
    pub agent: usize,
    pub instant: u64,
    pub events: u64,
}

/// The events heard since the last [`EventLog::take`], at most [`EventLog::CAP`]
/// (beyond that they are counted in `missed`, not kept).
#[derive(Debug, Default)]
pub struct EventLog {
    seen: Vec<EventSeen>,
    /// Per agent, the highest count logged (a repeated or stale sample is no event).
    last: Vec<u64>,
    pub missed: u64,
}

impl EventLog {
    pub const CAP: usize = 65_536;

    pub(super) fn push(&mut self, agent: usize, instant: u64, events: u64) {
        if agent == 0 {
            return;
        }
        if self.last.len() < agent {
            self.last.resize(agent, 0);
        }
        if events <= self.last[agent - 1] {
            return;
        }
        self.last[agent - 1] = events;
        if self.seen.len() < Self::CAP {
            self.seen.push(EventSeen {
                agent,
                instant,
                events,
            });
        } else {
            self.missed += 1;
        }
    }

    /// A new plan: the counts start again.
    pub(super) fn new_plan(&mut self) {
        self.last.clear();
    }

    /// The events logged since the last call, oldest first.
    pub fn take(&mut self) -> Vec<EventSeen> {
        std::mem::take(&mut self.seen)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_event_log_keeps_each_event_once_and_is_bounded() {
        let mut log = EventLog::default();
        log.push(2, 5, 1);
        log.push(2, 5, 1);
        log.push(1, 6, 1);
        log.push(2, 4, 0);
        log.push(2, 9, 2);
        let seen: Vec<(usize, u64)> = log.take().iter().map(|e| (e.agent, e.events)).collect();
        assert_eq!(seen, [(2, 1), (1, 1), (2, 2)]);
        assert!(log.take().is_empty());
        for k in 0..(EventLog::CAP as u64 + 3) {
            log.push(1, k, k + 2);
        }
        assert_eq!((log.take().len(), log.missed), (EventLog::CAP, 3));
    }
}
