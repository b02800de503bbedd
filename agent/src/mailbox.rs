//! Everything that reaches an agent, in one queue: neighbours' samples, the
//! coordinator's control messages and liveliness, and the shutdown signal.
//!
//! Outside the lockstep instants (set-up, real-time, the wait for `Stop`), the hub
//! (`crate::hub`) pushes raw bytes from the Zenoh callbacks into an unbounded channel;
//! this module decodes them on the agent's own task and files samples by instant with
//! [`Filer`] (the same checks as the lockstep state machine).

use std::collections::VecDeque;
use std::time::Duration;

use control::Sample;
use tokio::sync::mpsc;
use tokio::time::Instant;
use wire::members::SourceId;
use wire::Control;

use crate::filing::{Filer, Slot};
use crate::AgentError;

/// Why the process was asked to stop (from outside the protocol).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shutdown {
    Signal { name: &'static str, signo: i32 },
}

impl From<Shutdown> for AgentError {
    fn from(s: Shutdown) -> AgentError {
        match s {
            Shutdown::Signal { name, signo } => AgentError::Interrupted { name, signo },
        }
    }
}

/// One input of the agent.
#[derive(Debug)]
pub(crate) enum Input {
    /// Raw bytes on neighbour `pos`'s sample key (position in neighbour order).
    Sample {
        pos: usize,
        bytes: Vec<u8>,
        recv_ns: u64,
        source: Option<SourceId>,
    },
    /// Raw bytes on a control key, and the session that published them.
    Control(Vec<u8>, Option<SourceId>),
    /// Raw bytes on the external plant's measurement key, and their session.
    Measurement(Vec<u8>, Option<SourceId>),
    /// The coordinator's liveliness token appeared (true) or vanished (false).
    Coordinator(bool),
    Shutdown(Shutdown),
}

/// The agent's inbox.
pub(crate) struct Mailbox {
    rx: mpsc::UnboundedReceiver<Input>,
    /// The neighbours' samples (lent to the lockstep state machine during its run).
    pub files: Filer,
    /// Control messages received while waiting for something else.
    pub deferred: VecDeque<Control>,
    /// Phase name for error messages.
    pub phase: &'static str,
}

/// What one input amounted to.
enum Got {
    Control(Control),
    Nothing,
}

impl Mailbox {
    /// `coordinator`: the coordinator's session (see [`crate::members`]).
    pub fn new(
        rx: mpsc::UnboundedReceiver<Input>,
        ids: Vec<usize>,
        d: usize,
        m: usize,
        coordinator: SourceId,
    ) -> Self {
        Mailbox {
            rx,
            files: Filer::new(ids, d, m, coordinator),
            deferred: VecDeque::new(),
            phase: "starting",
        }
    }

    fn handle(&mut self, input: Input) -> Result<Got, AgentError> {
        match input {
            Input::Sample {
                pos,
                bytes,
                recv_ns,
                source,
            } => {
                self.files.file(pos, &bytes, recv_ns, source);
                Ok(Got::Nothing)
            }
            Input::Control(bytes, source) => Ok(match self.files.members.control(source, &bytes) {
                Some(c) => Got::Control(c),
                None => Got::Nothing,
            }),
            Input::Measurement(bytes, source) => {
                self.files.file_measurement(&bytes, source);
                Ok(Got::Nothing)
            }
            Input::Coordinator(true) => Ok(Got::Nothing),
            Input::Coordinator(false) => Err(AgentError::CoordinatorGone { phase: self.phase }),
            Input::Shutdown(s) => Err(s.into()),
        }
    }

    /// Waits for one input until `deadline`; `Ok(None)` when it passed.
    async fn recv_until(&mut self, deadline: Instant) -> Result<Option<Got>, AgentError> {
        match tokio::time::timeout_at(deadline, self.rx.recv()).await {
            Err(_) => Ok(None),
            Ok(None) => Err(AgentError::Protocol("input channel closed".into())),
            Ok(Some(input)) => self.handle(input).map(Some),
        }
    }

    /// The next control message, filing samples meanwhile.
    pub async fn next_control(
        &mut self,
        wait: Duration,
        what: &str,
    ) -> Result<Control, AgentError> {
        if let Some(c) = self.deferred.pop_front() {
            return Ok(c);
        }
        let deadline = Instant::now() + wait;
        loop {
            match self.recv_until(deadline).await? {
                Some(Got::Control(c)) => return Ok(c),
                Some(Got::Nothing) => {}
                None => {
                    return Err(AgentError::Deadline {
                        what: what.to_owned(),
                        ms: wait.as_millis() as u64,
                    })
                }
            }
        }
    }

    /// Waits until every `(pos, instant, is_event)` in `need` is filed. A `Stop`
    /// arriving meanwhile ends the wait with `Ok(false)`; other control messages are
    /// kept for later.
    pub async fn wait_samples(
        &mut self,
        need: &[(usize, Slot)],
        wait: Duration,
    ) -> Result<bool, AgentError> {
        let deadline = Instant::now() + wait;
        loop {
            if need.iter().all(|&(pos, slot)| self.files.has(pos, slot)) {
                return Ok(true);
            }
            match self.recv_until(deadline).await? {
                Some(Got::Control(Control::Stop)) => return Ok(false),
                Some(Got::Control(c)) => self.deferred.push_back(c),
                Some(Got::Nothing) => {}
                None => {
                    return Err(AgentError::Deadline {
                        what: self.files.describe_missing(need),
                        ms: wait.as_millis() as u64,
                    });
                }
            }
        }
    }

    /// Waits for the external plant's first measurement (the vehicle at t = 0) and
    /// takes it; control messages meanwhile are kept for later.
    pub async fn first_measurement(
        &mut self,
        wait: Duration,
        id: usize,
    ) -> Result<(u64, Vec<f64>), AgentError> {
        let deadline = Instant::now() + wait;
        loop {
            if let Some(m) = self.files.plant.as_mut().and_then(|p| p.take()) {
                return Ok(m);
            }
            match self.recv_until(deadline).await? {
                Some(Got::Control(c)) => self.deferred.push_back(c),
                Some(Got::Nothing) => {}
                None => {
                    return Err(AgentError::PlantSilent {
                        id,
                        what: "no first measurement (the vehicle's state at t = 0)".into(),
                        ms: wait.as_millis() as u64,
                    })
                }
            }
        }
    }

    /// Takes neighbour `pos`'s sample of `slot`, dropping older ones.
    pub fn take(&mut self, pos: usize, slot: Slot) -> Option<Sample> {
        self.files.take(pos, slot)
    }

    /// Takes every sample of neighbour `pos`, oldest first, with its arrival time.
    pub fn take_all(&mut self, pos: usize) -> Vec<(Slot, u64, Sample)> {
        self.files.take_all(pos)
    }

    /// Files everything already queued, without waiting. Returns whether a `Stop`
    /// was among it; other control messages are kept for later.
    pub fn drain(&mut self) -> Result<bool, AgentError> {
        let mut stop = false;
        while let Ok(input) = self.rx.try_recv() {
            match self.handle(input)? {
                Got::Control(Control::Stop) => stop = true,
                Got::Control(c) => self.deferred.push_back(c),
                Got::Nothing => {}
            }
        }
        Ok(stop)
    }

    /// Files everything already queued, without waiting, keeping every control
    /// message (`Stop` included) for later, in order: the hand-over to the lockstep
    /// state machine.
    pub fn settle(&mut self) -> Result<(), AgentError> {
        while let Ok(input) = self.rx.try_recv() {
            if let Got::Control(c) = self.handle(input)? {
                self.deferred.push_back(c);
            }
        }
        Ok(())
    }

    /// Takes a control message kept for later, if any.
    pub fn take_deferred(&mut self) -> Option<Control> {
        self.deferred.pop_front()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wire::{encode, SampleMsg};

    fn msg(agent: u32, instant: u64, initial: bool) -> Vec<u8> {
        encode(&SampleMsg {
            agent,
            instant,
            initial,
            events: u64::from(!initial) * instant,
            sent_unix_ns: 0,
            state: vec![1.0, 2.0],
            comp: vec![3.0],
        })
    }

    #[tokio::test]
    async fn files_good_samples_and_counts_bad_ones() {
        let (tx, rx) = mpsc::unbounded_channel();
        let coordinator = [9; 16];
        let mut mb = Mailbox::new(rx, vec![4, 7], 2, 1, coordinator);
        let mut sources = vec![[0u8; 16]; 7];
        sources[3] = [4; 16];
        sources[6] = [7; 16];
        let members = encode(&Control::Members { sources });
        // Members from a stranger first: ignored, so agent 7 stays unknown.
        tx.send(Input::Control(members.clone(), Some([1; 16])))
            .unwrap();
        let send = |pos, bytes, from: u8| {
            tx.send(Input::Sample {
                pos,
                bytes,
                recv_ns: 10,
                source: Some([from; 16]),
            })
            .unwrap()
        };
        send(1, msg(7, 0, true), 7); // foreign: the table is not known yet
        tx.send(Input::Control(members, Some(coordinator))).unwrap();
        send(0, msg(4, 0, true), 4);
        send(1, msg(7, 0, true), 7);
        send(0, msg(4, 3, false), 4);
        send(0, msg(4, 3, false), 4); // a replay: stale
        send(0, b"garbage".to_vec(), 4); // malformed
        send(0, b"garbage".to_vec(), 1); // a stranger: foreign
        send(1, msg(4, 3, false), 7); // wrong sender for that key
        let mut bad = msg(7, 3, false);
        bad.push(0); // trailing byte
        send(1, bad, 7);
        assert!(!mb.drain().unwrap());
        assert_eq!(mb.files.dropped, 3);
        let rejected = mb.files.members.rejected();
        assert_eq!((rejected.foreign, rejected.stale), (2, 1));
        assert_eq!(mb.files.members.foreign_controls(), 1);
        let ok = mb
            .wait_samples(
                &[(0, (0, false)), (1, (0, false)), (0, (3, true))],
                Duration::from_millis(10),
            )
            .await
            .unwrap();
        assert!(ok);
        assert!(mb.take(0, (0, false)).is_some());
        assert!(mb.take(0, (3, true)).is_some());
        let missing = mb
            .wait_samples(&[(1, (5, true))], Duration::from_millis(10))
            .await;
        assert!(matches!(missing, Err(AgentError::Deadline { .. })));
    }
}
