//! One listener's whole view of who may speak: control only from the coordinator's
//! session, the `Members` table it sends applied, and every sample through the
//! [`Gate`] of the senders it listens to.
//!
//! Why here and not in the agent: an agent process (its neighbours) and the live
//! views of the coordinator and `monitor` (every agent) apply the same rule, and
//! they share this one sans-IO implementation; they only log and count around it.
//! The coordinator's session is known to the listener from a message it already
//! trusts (an agent: the source info of its slice reply; the views: the
//! coordinator's own session, or `run.json`).

use crate::members::{Gate, SourceId, Verdict};
use crate::msg::{decode_control, Control, SampleMsg};
use crate::WireError;

/// Why a control message was not taken.
#[derive(Debug, Clone, PartialEq)]
pub enum Refused {
    /// Not from the coordinator's session.
    Foreign,
    /// From the coordinator, but not a valid `Control`.
    Malformed(WireError),
}

/// A listener's gate: senders are the agents `ids` (1-based), in the listener's
/// order (the gate's positions).
#[derive(Debug, Clone, Default)]
pub struct MemberGate {
    coordinator: SourceId,
    /// 1-based ids of the senders, by position.
    ids: Vec<usize>,
    /// The senders' samples, by position.
    pub gate: Gate,
    /// Control messages not from the coordinator's session.
    pub foreign_controls: u64,
}

impl MemberGate {
    /// A gate for the agents `ids`, taking control only from `coordinator`.
    pub fn new(coordinator: SourceId, ids: Vec<usize>) -> MemberGate {
        let gate = Gate::new(ids.len());
        MemberGate {
            coordinator,
            ids,
            gate,
            foreign_controls: 0,
        }
    }

    /// A gate for every agent of an `n`-agent swarm (position id − 1): the live views.
    pub fn for_all(coordinator: SourceId, n: usize) -> MemberGate {
        MemberGate::new(coordinator, (1..=n).collect())
    }

    /// The 1-based id of the sender at `pos` (0 if none).
    pub fn id_at(&self, pos: usize) -> usize {
        self.ids.get(pos).copied().unwrap_or(0)
    }

    /// Applies a `Members` table (the session of agent id at index id − 1).
    pub fn apply_members(&mut self, sources: &[SourceId]) {
        for (pos, &id) in self.ids.iter().enumerate() {
            if let Some(&s) = id.checked_sub(1).and_then(|i| sources.get(i)) {
                self.gate.set_source(pos, s);
            }
        }
    }

    /// Whether the sample key of sender `pos` may carry a message from `from`
    /// (counted as foreign if not).
    pub fn sample_source(&mut self, pos: usize, from: Option<SourceId>) -> bool {
        self.gate.check_source(pos, from)
    }

    /// Whether `msg` is newer than sender `pos`'s last sample (counted as stale if not).
    pub fn sample_fresh(&mut self, pos: usize, msg: &SampleMsg) -> bool {
        self.gate.fresh(pos, msg)
    }

    /// Both checks on a decoded sample of sender `pos` from session `from`.
    pub fn admit(&mut self, pos: usize, from: Option<SourceId>, msg: &SampleMsg) -> Verdict {
        self.gate.admit(pos, from, msg)
    }

    /// The control message in `bytes` from session `from`, if it is the coordinator's
    /// and well formed; `Members` is applied here and gives `Ok(None)`.
    pub fn control(
        &mut self,
        from: Option<SourceId>,
        bytes: &[u8],
    ) -> Result<Option<Control>, Refused> {
        if from != Some(self.coordinator) {
            self.foreign_controls += 1;
            return Err(Refused::Foreign);
        }
        match decode_control(bytes) {
            Ok(Control::Members { sources }) => {
                self.apply_members(&sources);
                Ok(None)
            }
            Ok(c) => Ok(Some(c)),
            Err(e) => Err(Refused::Malformed(e)),
        }
    }
}

/// A session id as 32 lowercase hex digits (its bytes in order), as `run.json`
/// holds it.
pub fn source_hex(id: &SourceId) -> String {
    id.iter().map(|b| format!("{b:02x}")).collect()
}

/// The session id [`source_hex`] wrote; `None` unless exactly 32 hex digits.
pub fn parse_source_hex(text: &str) -> Option<SourceId> {
    let bytes = text.as_bytes();
    if bytes.len() != 32 || !bytes.iter().all(u8::is_ascii_hexdigit) {
        return None;
    }
    let mut id = [0u8; 16];
    for (i, b) in id.iter_mut().enumerate() {
        *b = u8::from_str_radix(&text[2 * i..2 * i + 2], 16).ok()?;
    }
    Some(id)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::encode;

    const COORD: SourceId = [9; 16];

    fn sample(agent: u32, initial: bool, events: u64, instant: u64) -> SampleMsg {
        SampleMsg {
            agent,
            instant,
            initial,
            events,
            sent_unix_ns: 0,
            state: vec![],
            comp: vec![],
        }
    }

    #[test]
    fn control_only_from_the_coordinator_and_members_applied() {
        let mut a = MemberGate::new(COORD, vec![4, 7]);
        let stop = encode(&Control::Stop);
        assert_eq!(a.control(None, &stop), Err(Refused::Foreign));
        assert_eq!(a.control(Some([1; 16]), &stop), Err(Refused::Foreign));
        assert_eq!(a.foreign_controls, 2);
        assert_eq!(a.control(Some(COORD), &stop), Ok(Some(Control::Stop)));
        assert!(matches!(
            a.control(Some(COORD), b"junk"),
            Err(Refused::Malformed(_))
        ));
        let mut sources = vec![[0u8; 16]; 7];
        sources[3] = [4; 16];
        sources[6] = [7; 16];
        let members = encode(&Control::Members { sources });
        // Members from a stranger changes nothing.
        assert_eq!(a.control(Some([4; 16]), &members), Err(Refused::Foreign));
        assert!(!a.sample_source(0, Some([4; 16])));
        assert_eq!(a.control(Some(COORD), &members), Ok(None));
        assert!(a.sample_source(0, Some([4; 16])));
        assert!(!a.sample_source(1, Some([4; 16])));
        let m = sample(7, true, 0, 0);
        assert!(a.sample_fresh(1, &m));
        assert!(!a.sample_fresh(1, &m));
        assert_eq!(a.gate.rejected.foreign, 2);
        assert_eq!(a.gate.rejected.stale, 1);
        assert_eq!((a.id_at(1), a.id_at(5)), (7, 0));
    }

    #[test]
    fn session_ids_in_hex() {
        let id: SourceId = [0, 1, 0xab, 0xff, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16];
        let text = source_hex(&id);
        assert_eq!(text, "0001abff05060708090a0b0c0d0e0f10");
        assert_eq!(parse_source_hex(&text), Some(id));
        assert_eq!(parse_source_hex(&text[1..]), None);
        assert_eq!(parse_source_hex("zz01abff05060708090a0b0c0d0e0f10"), None);
        assert_eq!(parse_source_hex("+001abff05060708090a0b0c0d0e0f10"), None);
    }

    #[test]
    fn a_view_of_every_agent_follows_a_restart() {
        let mut v = MemberGate::for_all(COORD, 2);
        let (old, new) = ([1; 16], [3; 16]);
        v.apply_members(&[old, [2; 16]]);
        assert_eq!(
            v.admit(0, Some(old), &sample(1, true, 0, 0)),
            Verdict::Accept
        );
        assert_eq!(
            v.admit(0, Some(old), &sample(1, false, 4, 9)),
            Verdict::Accept
        );
        // Agent 1 restarted: its old session is foreign, its new one goes on from
        // what was taken from the old one.
        v.apply_members(&[new, [2; 16]]);
        assert_eq!(
            v.admit(0, Some(old), &sample(1, false, 5, 10)),
            Verdict::Foreign
        );
        assert_eq!(
            v.admit(0, Some(new), &sample(1, false, 4, 9)),
            Verdict::Stale
        );
        assert_eq!(
            v.admit(0, Some(new), &sample(1, false, 5, 10)),
            Verdict::Accept
        );
        // A stranger on agent 2's key.
        assert_eq!(
            v.admit(1, Some(new), &sample(2, true, 0, 0)),
            Verdict::Foreign
        );
    }
}
