//! One input as a Zenoh callback (or the shutdown watcher) hands it over, borrowed.
//!
//! Why this exists: the subscriptions (`subscriptions.rs`) produce it, the hub routes it and
//! the lockstep state machine (`instants.rs`) consumes it; none of them owns it.

use wire::members::SourceId;

use crate::mailbox::{Input, Shutdown};

/// One input, borrowed from the callback that received it.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Incoming<'a> {
    /// Raw bytes on neighbour `pos`'s sample key (position in neighbour order).
    Sample {
        pos: usize,
        bytes: &'a [u8],
        recv_ns: u64,
        /// The publishing session, from the sample's source info.
        source: Option<SourceId>,
    },
    /// Raw bytes on a control key, and the publishing session.
    Control(&'a [u8], Option<SourceId>),
    /// Raw bytes on the external plant's measurement key, and the publishing session.
    Measurement(&'a [u8], Option<SourceId>),
    /// The coordinator's liveliness token appeared (true) or vanished (false).
    Coordinator(bool),
    Shutdown(Shutdown),
}

impl Incoming<'_> {
    pub(crate) fn to_input(self) -> Input {
        match self {
            Incoming::Sample {
                pos,
                bytes,
                recv_ns,
                source,
            } => Input::Sample {
                pos,
                bytes: bytes.to_vec(),
                recv_ns,
                source,
            },
            Incoming::Control(bytes, source) => Input::Control(bytes.to_vec(), source),
            Incoming::Measurement(bytes, source) => Input::Measurement(bytes.to_vec(), source),
            Incoming::Coordinator(up) => Input::Coordinator(up),
            Incoming::Shutdown(s) => Input::Shutdown(s),
        }
    }
}
