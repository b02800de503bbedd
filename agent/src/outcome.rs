//! How an agent's instants ended, and what the lockstep state machine hands back.
//!
//! Why this exists: the protocol, the hub, the lockstep and real-time loops all speak
//! of the outcome; this leaf belongs to none of them.

use crate::compute::Core;
use crate::outbox::Outbox;
use crate::AgentError;

/// How the instants ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Ended {
    /// Every instant ran.
    Completed,
    /// The coordinator sent `Stop` first.
    Stopped,
}

/// What the lockstep run gives back: the agent's computation, its publishers, and how
/// it ended.
pub(crate) struct Returned {
    pub core: Core,
    pub out: Outbox,
    pub result: Result<Ended, AgentError>,
}
