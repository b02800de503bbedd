//! Why a run stopped early, always naming the agent (id and pid) when one is to blame:
//! "agent 5 (pid 1234) died mid-run: killed by signal 9 (SIGKILL)".

use std::fmt;

/// A failure of the swarm during a run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RunFailure {
    /// The process exited before its final status.
    Died { id: usize, pid: u32, how: String },
    /// Its liveliness token vanished while the process still runs.
    Lost { id: usize, pid: u32 },
    /// No sign of life within the hang timeout.
    Hung { id: usize, pid: u32, what: String },
    /// The agent reported a failure.
    Failed {
        id: usize,
        pid: u32,
        message: String,
    },
    /// The agent broke the protocol.
    Protocol { id: usize, pid: u32, what: String },
    /// Something expected from several agents did not come in time.
    Deadline { what: String, ms: u64 },
    /// A host daemon went away mid-run, and these agents with it.
    HostLost { host: String, ids: Vec<usize> },
    /// Under `--restart`, a host lost mid-run whose agents could not be restarted:
    /// `why` (it did not come back in time, a restart budget was spent, its restart
    /// order failed).
    HostNotRecovered {
        host: String,
        ids: Vec<usize>,
        why: String,
    },
}

impl fmt::Display for RunFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunFailure::Died { id, pid, how } => {
                write!(f, "agent {id} (pid {pid}) died mid-run: {how}")
            }
            RunFailure::Lost { id, pid } => write!(
                f,
                "agent {id} (pid {pid}) lost its zenoh session mid-run (liveliness token gone)"
            ),
            RunFailure::Hung { id, pid, what } => write!(f, "agent {id} (pid {pid}) hung: {what}"),
            RunFailure::Failed { id, pid, message } => {
                write!(f, "agent {id} (pid {pid}) failed: {message}")
            }
            RunFailure::Protocol { id, pid, what } => {
                write!(f, "agent {id} (pid {pid}) broke the protocol: {what}")
            }
            RunFailure::Deadline { what, ms } => write!(f, "deadline: {what} within {ms} ms"),
            RunFailure::HostLost { host, ids } => write!(
                f,
                "host {host} was lost mid-run (its liveliness token went away), and with it \
                 agents {}",
                id_list(ids, 20)
            ),
            RunFailure::HostNotRecovered { host, ids, why } => write!(
                f,
                "host {host} was lost mid-run (its liveliness token went away), and with it \
                 agents {}: {why}",
                id_list(ids, 20)
            ),
        }
    }
}

impl std::error::Error for RunFailure {}

/// "agents 3, 7 and 9" style list of ids, cut after `max`.
pub fn id_list(ids: &[usize], max: usize) -> String {
    let mut s: Vec<String> = ids.iter().take(max).map(|i| i.to_string()).collect();
    if ids.len() > max {
        s.push(format!("… ({} in all)", ids.len()));
    }
    s.join(", ")
}
