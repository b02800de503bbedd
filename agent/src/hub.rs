//! Where every Zenoh callback (and the shutdown watcher) delivers its input: either
//! into the async mailbox's channel (set-up, real-time, the wait for `Stop`), or,
//! during the lockstep instants, straight into the synchronous state machine of
//! [`crate::instants::Instants`], which then steps and publishes on the callback's
//! own thread: one thread wake-up per instant instead of three.
//!
//! Both ends sit behind one std `Mutex`, taken by every delivery, so switching between
//! them loses and reorders nothing: the hand-over drains the channel under the lock.
//! The lock is held while the state machine publishes; that cannot re-enter a callback
//! of this agent, which subscribes to none of the keys it publishes on.

use std::sync::{Mutex, MutexGuard};
use std::time::Instant;

use tokio::sync::{mpsc, Notify};

use crate::compute::Core;
use crate::incoming::Incoming;
use crate::instants::{Instants, Settings};
use crate::mailbox::{Input, Mailbox};
use crate::outbox::Outbox;
use crate::outcome::Returned;
use crate::AgentError;

struct State {
    tx: mpsc::UnboundedSender<Input>,
    /// The lockstep state machine, from the hand-over until the async side takes it
    /// back; once it has an outcome, inputs go to the channel again.
    run: Option<Instants>,
}

/// The agent's single entry point for inputs.
pub(crate) struct Hub {
    state: Mutex<State>,
    /// Signalled when the lockstep run has an outcome.
    finished: Notify,
}

impl Hub {
    pub fn new(tx: mpsc::UnboundedSender<Input>) -> Hub {
        Hub {
            state: Mutex::new(State { tx, run: None }),
            finished: Notify::new(),
        }
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic elsewhere must not turn into one here: the state stays usable.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Delivers one input (called from the Zenoh callbacks and the shutdown watcher).
    pub fn deliver(&self, input: Incoming<'_>) {
        let mut st = self.lock();
        if let Some(run) = st.run.as_mut().filter(|r| !r.is_finished()) {
            run.on(input);
            if run.is_finished() {
                self.finished.notify_one();
            }
            return;
        }
        // The receiver lives as long as the agent's run; after it, nothing listens.
        let _ = st.tx.send(input.to_input());
    }

    /// Hands `core` and `out` to the lockstep state machine after `Start{Lockstep}`:
    /// files whatever is queued in `mb`, moves its samples and deferred control
    /// messages over, and publishes instant 0. From here on the callbacks drive the
    /// instants; [`Hub::wait_lockstep`] waits for the end.
    pub fn begin_lockstep(
        &self,
        mb: &mut Mailbox,
        core: Core,
        out: Outbox,
        settings: Settings,
    ) -> Result<(), Box<Returned>> {
        let mut st = self.lock();
        if let Err(e) = mb.settle() {
            return Err(Box::new(Returned {
                core,
                out,
                result: Err(e),
            }));
        }
        let files = std::mem::take(&mut mb.files);
        let deferred = std::mem::take(&mut mb.deferred);
        st.run = Some(Instants::start(core, out, files, deferred, settings));
        Ok(())
    }

    /// Waits until the lockstep run has an outcome (or one of its deadlines passes)
    /// and takes the state machine back; its filed samples return to `mb`.
    pub async fn wait_lockstep(&self, mb: &mut Mailbox) -> Result<Returned, AgentError> {
        loop {
            let next = {
                let mut st = self.lock();
                match st.run.as_mut() {
                    None => {
                        return Err(AgentError::Protocol(
                            "the lockstep run was never started".into(),
                        ))
                    }
                    Some(run) => run.check_deadline(Instant::now()),
                }
            };
            match next {
                Some(deadline) => {
                    let deadline = tokio::time::Instant::from_std(deadline);
                    tokio::select! {
                        _ = self.finished.notified() => {}
                        _ = tokio::time::sleep_until(deadline) => {}
                    }
                }
                None => break,
            }
        }
        let run = self.lock().run.take();
        let Some(run) = run else {
            return Err(AgentError::Protocol("the lockstep run went missing".into()));
        };
        let (core, out, files, deferred, result) = run.into_parts();
        mb.files = files;
        // Kept controls come before anything queued since the outcome.
        for c in deferred.into_iter().rev() {
            mb.deferred.push_front(c);
        }
        Ok(Returned { core, out, result })
    }
}
