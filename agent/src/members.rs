//! Only members speak: the agent's gate in front of filing and of the protocol.
//!
//! A neighbour's sample passes only if the Zenoh session that published it (its
//! source info) is the one the coordinator bound to that neighbour
//! (`Control::Members`) and it is newer than the last one held from it; a control
//! message passes only if it comes from the coordinator's session, learnt from the
//! source info of the slice reply, the answer this agent already trusts for its whole
//! configuration. The rule itself is `wire::listener::MemberGate` (the live views
//! apply the same one); this wrapper logs the rejections, which are counted apart for
//! the final status. `Members` itself is applied there and never reaches the protocol.

use wire::listener::{self, Refused};
use wire::members::SourceId;
use wire::{self, Control};

/// The agent's view of who may speak: the shared gate, over its neighbours (in
/// neighbour order).
#[derive(Debug, Clone, Default)]
pub(crate) struct MemberGate {
    inner: listener::MemberGate,
}

/// Logs the first rejection of a kind as a warning, the rest at debug level: a
/// stranger flooding the keys must not flood the agent's log too.
fn note(count: u64, what: std::fmt::Arguments<'_>) {
    if count == 1 {
        tracing::warn!("{what} (further ones at debug level)");
    } else {
        tracing::debug!("{what}");
    }
}

impl MemberGate {
    pub fn new(coordinator: SourceId, ids: Vec<usize>) -> MemberGate {
        MemberGate {
            inner: listener::MemberGate::new(coordinator, ids),
        }
    }

    /// The samples rejected so far.
    pub fn rejected(&self) -> wire::members::Rejections {
        self.inner.gate.rejected
    }

    /// Control messages not from the coordinator's session.
    pub fn foreign_controls(&self) -> u64 {
        self.inner.foreign_controls
    }

    /// Whether neighbour `pos`'s sample key may carry a message from `from`
    /// (counted as foreign if not).
    pub fn sample_source(&mut self, pos: usize, from: Option<SourceId>) -> bool {
        let ok = self.inner.sample_source(pos, from);
        if !ok {
            note(
                self.inner.gate.rejected.foreign,
                format_args!(
                    "rejected a sample on agent {}'s key from another session",
                    self.inner.id_at(pos)
                ),
            );
        }
        ok
    }

    /// Whether `msg` is newer than neighbour `pos`'s last sample (counted as stale if
    /// not).
    pub fn sample_fresh(&mut self, pos: usize, msg: &wire::SampleMsg) -> bool {
        let ok = self.inner.sample_fresh(pos, msg);
        if !ok {
            note(
                self.inner.gate.rejected.stale,
                format_args!(
                    "rejected agent {}'s sample of instant {} (events {}): not newer than the last one held",
                    msg.agent, msg.instant, msg.events
                ),
            );
        }
        ok
    }

    /// The control message in `bytes` from session `from`, if it is the coordinator's
    /// and well formed; `Members` is applied here and gives `None`.
    pub fn control(&mut self, from: Option<SourceId>, bytes: &[u8]) -> Option<Control> {
        match self.inner.control(from, bytes) {
            Ok(c) => c,
            Err(Refused::Foreign) => {
                note(
                    self.inner.foreign_controls,
                    format_args!("rejected a control message from another session"),
                );
                None
            }
            Err(Refused::Malformed(e)) => {
                tracing::warn!("ignored a malformed control message: {e}");
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wire::{encode, SampleMsg};

    const COORD: SourceId = [9; 16];

    #[test]
    fn control_only_from_the_coordinator_and_members_applied() {
        let mut a = MemberGate::new(COORD, vec![4, 7]);
        let stop = encode(&Control::Stop);
        assert_eq!(a.control(None, &stop), None);
        assert_eq!(a.control(Some([1; 16]), &stop), None);
        assert_eq!(a.foreign_controls(), 2);
        assert_eq!(a.control(Some(COORD), &stop), Some(Control::Stop));
        assert_eq!(a.control(Some(COORD), b"junk"), None);
        let mut sources = vec![[0u8; 16]; 7];
        sources[3] = [4; 16];
        sources[6] = [7; 16];
        let members = encode(&Control::Members { sources });
        assert_eq!(a.control(Some(COORD), &members), None);
        assert!(a.sample_source(0, Some([4; 16])));
        assert!(!a.sample_source(1, Some([4; 16])));
        let m = SampleMsg {
            agent: 7,
            instant: 0,
            initial: true,
            events: 0,
            sent_unix_ns: 0,
            state: vec![],
            comp: vec![],
        };
        assert!(a.sample_fresh(1, &m));
        assert!(!a.sample_fresh(1, &m));
        assert_eq!(a.rejected().foreign, 1);
        assert_eq!(a.rejected().stale, 1);
    }
}
