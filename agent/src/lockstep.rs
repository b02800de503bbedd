//! The lockstep run's driver: hands the agent to the state machine (`instants.rs`),
//! which the Zenoh callbacks step through the hub, and waits for its outcome.

use crate::compute::Core;
use crate::hub::Hub;
use crate::instants::Settings;
use crate::mailbox::Mailbox;
use crate::outbox::Outbox;
use crate::outcome::Returned;
use crate::AgentError;

/// Runs the lockstep instants: hands `core` and `out` to the state machine, waits
/// for the outcome and takes them back. `Err` only if the state machine went missing
/// (the hub never lets that happen), in which case `core` and `out` are lost.
pub(crate) async fn run(
    hub: &Hub,
    mb: &mut Mailbox,
    core: Core,
    out: Outbox,
    settings: Settings,
) -> Result<Returned, AgentError> {
    mb.phase = "lockstep run";
    if let Err(back) = hub.begin_lockstep(mb, core, out, settings) {
        return Ok(*back);
    }
    hub.wait_lockstep(mb).await
}
