//! Who may speak on a run's sample keys, and whether what they say is new.
//!
//! Anyone who can reach the router can publish on `affine/<run>/agent/<id>/sample`.
//! A sample is accepted (filed by an agent, counted by the coordinator) only if it
//! comes from the session that owns that agent in this run and is newer than the last
//! one accepted from it; everything else is rejected and counted apart: *foreign*
//! (another session, or none named) or *stale* (a replay, or out of order).
//!
//! The session is named by its 16-byte Zenoh id as the publisher declares it in the
//! sample's source info: the agent and the coordinator read it from zenoh, this
//! module only compares bytes (no zenoh here). The coordinator binds each agent id
//! to the session that asked for that agent's slice and tells every agent the table
//! (`wire::Control::Members`). Source info is declared by the publisher, not checked
//! by zenoh: a client that lies about it passes this gate, and is kept out by the
//! router's authentication instead (see `README.md`, "Strangers on the router").
//!
//! Newer: a sender's `events` counter is strictly increasing (its initial broadcast
//! has 0), and its instants never go back.

use crate::msg::SampleMsg;
pub use crate::vocab::SourceId;

/// What the gate says of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Accept,
    /// Not from the session that owns the key (or from no named session).
    Foreign,
    /// From the owner, but not newer than the last one accepted: a replay or out of
    /// order.
    Stale,
}

/// Samples rejected so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Rejections {
    pub foreign: u64,
    pub stale: u64,
}

#[derive(Debug, Clone, Copy, Default)]
struct Sender {
    /// The owning session, once known.
    source: Option<SourceId>,
    /// (events, instant) of the last sample accepted.
    last: Option<(u64, u64)>,
}

/// The gate for a fixed list of senders (indices chosen by the caller: agent index
/// at the coordinator, neighbour position at an agent).
#[derive(Debug, Clone, Default)]
pub struct Gate {
    senders: Vec<Sender>,
    pub rejected: Rejections,
}

impl Gate {
    /// A gate for `n` senders, none of them known yet (everything is foreign until
    /// [`Gate::set_source`]).
    pub fn new(n: usize) -> Gate {
        Gate {
            senders: vec![Sender::default(); n],
            rejected: Rejections::default(),
        }
    }

    /// Sender `i` is the session `source` from now on (a restarted agent gets a new
    /// session; what was accepted from the old one still bounds what is new).
    pub fn set_source(&mut self, i: usize, source: SourceId) {
        if let Some(s) = self.senders.get_mut(i) {
            s.source = Some(source);
        }
    }

    /// The session of sender `i`, if known.
    pub fn source(&self, i: usize) -> Option<SourceId> {
        self.senders.get(i).and_then(|s| s.source)
    }

    /// Whether `from` is sender `i`'s session (counts a foreign message if not).
    pub fn check_source(&mut self, i: usize, from: Option<SourceId>) -> bool {
        let ok = from.is_some() && self.source(i) == from;
        if !ok {
            self.rejected.foreign += 1;
        }
        ok
    }

    /// Judges `msg` received from session `from` as sender `i`'s sample
    /// ([`Gate::check_source`], then [`Gate::fresh`]).
    pub fn admit(&mut self, i: usize, from: Option<SourceId>, msg: &SampleMsg) -> Verdict {
        if !self.check_source(i, from) {
            Verdict::Foreign
        } else if !self.fresh(i, msg) {
            Verdict::Stale
        } else {
            Verdict::Accept
        }
    }

    /// Whether `msg` is newer than the last sample accepted from sender `i`:
    /// remembers it if so, counts a stale one if not.
    pub fn fresh(&mut self, i: usize, msg: &SampleMsg) -> bool {
        let ok = match self.senders.get_mut(i) {
            Some(s) if newer(s.last, msg) => {
                s.last = Some((msg.events, msg.instant));
                true
            }
            _ => false,
        };
        if !ok {
            self.rejected.stale += 1;
        }
        ok
    }
}

/// Whether `msg` comes after `last` in its sender's sequence.
fn newer(last: Option<(u64, u64)>, msg: &SampleMsg) -> bool {
    if msg.initial {
        return last.is_none() && msg.events == 0 && msg.instant == 0;
    }
    msg.events >= 1
        && match last {
            None => true,
            Some((events, instant)) => msg.events > events && msg.instant >= instant,
        }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(initial: bool, events: u64, instant: u64) -> SampleMsg {
        SampleMsg {
            agent: 1,
            instant,
            initial,
            events,
            sent_unix_ns: 0,
            state: vec![],
            comp: vec![],
        }
    }

    const A: SourceId = [1; 16];
    const B: SourceId = [2; 16];

    #[test]
    fn only_the_owner_and_only_newer() {
        let mut g = Gate::new(2);
        // Unknown owner: foreign.
        assert_eq!(g.admit(0, Some(A), &msg(true, 0, 0)), Verdict::Foreign);
        g.set_source(0, A);
        assert_eq!(g.admit(0, None, &msg(true, 0, 0)), Verdict::Foreign);
        assert_eq!(g.admit(0, Some(B), &msg(true, 0, 0)), Verdict::Foreign);
        assert_eq!(g.admit(0, Some(A), &msg(true, 0, 0)), Verdict::Accept);
        // A replayed initial sample.
        assert_eq!(g.admit(0, Some(A), &msg(true, 0, 0)), Verdict::Stale);
        assert_eq!(g.admit(0, Some(A), &msg(false, 1, 0)), Verdict::Accept);
        assert_eq!(g.admit(0, Some(A), &msg(false, 2, 7)), Verdict::Accept);
        // Replays and out of order.
        assert_eq!(g.admit(0, Some(A), &msg(false, 2, 7)), Verdict::Stale);
        assert_eq!(g.admit(0, Some(A), &msg(false, 1, 0)), Verdict::Stale);
        assert_eq!(g.admit(0, Some(A), &msg(false, 3, 6)), Verdict::Stale);
        assert_eq!(g.admit(0, Some(A), &msg(false, 0, 9)), Verdict::Stale);
        // Gaps are fine (a sample lost on the way).
        assert_eq!(g.admit(0, Some(A), &msg(false, 5, 9)), Verdict::Accept);
        // A restart: new session, the sequence goes on.
        g.set_source(0, B);
        assert_eq!(g.admit(0, Some(A), &msg(false, 6, 10)), Verdict::Foreign);
        assert_eq!(g.admit(0, Some(B), &msg(false, 5, 9)), Verdict::Stale);
        assert_eq!(g.admit(0, Some(B), &msg(false, 6, 10)), Verdict::Accept);
        // Out of range: foreign, no panic.
        assert_eq!(g.admit(9, Some(A), &msg(true, 0, 0)), Verdict::Foreign);
        assert_eq!(
            g.rejected,
            Rejections {
                foreign: 5,
                stale: 6
            }
        );
    }

    #[test]
    fn a_first_event_without_initial_is_accepted() {
        let mut g = Gate::new(1);
        g.set_source(0, A);
        assert_eq!(g.admit(0, Some(A), &msg(false, 3, 40)), Verdict::Accept);
        assert_eq!(g.admit(0, Some(A), &msg(true, 0, 0)), Verdict::Stale);
    }
}
