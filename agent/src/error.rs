//! Why an agent process stops before the end of its run, and its exit code.

use net::NetError;
use wire::WireError;

/// What ended an agent early. Each message says what the agent was doing.
#[derive(Debug, thiserror::Error)]
pub enum AgentError {
    #[error("agent id {id} does not exist (ids are 1-based)")]
    BadId { id: usize },
    #[error("the coordinator's slice of the scenario for agent {id}: {message}")]
    Slice { id: usize, message: String },
    #[error("a bad slice of the scenario for agent {id}: {source}")]
    BadSlice {
        id: usize,
        #[source]
        source: WireError,
    },
    #[error("{0}")]
    BadRun(String),
    #[error("{0}")]
    Net(#[from] NetError),
    #[error("zenoh: {what}: {message}")]
    Zenoh { what: String, message: String },
    #[error("the coordinator is gone ({phase})")]
    CoordinatorGone { phase: &'static str },
    #[error("interrupted by {name}")]
    Interrupted { name: &'static str, signo: i32 },
    #[error("the parent process is gone")]
    ParentGone,
    #[error("deadline: {what} not received within {ms} ms")]
    Deadline { what: String, ms: u64 },
    #[error("agent {id}'s plant: {what} within {ms} ms (is its plant process running? see docs/plant.md)")]
    PlantSilent { id: usize, what: String, ms: u64 },
    #[error("protocol: {0}")]
    Protocol(String),
    #[error("target: {0}")]
    Target(String),
    #[error("{0}")]
    Diverged(control::Diverged),
    #[error("writing the trace {path}: {message}")]
    Trace { path: String, message: String },
}

impl AgentError {
    /// Process exit code: 128 + signal for a signal, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            AgentError::Interrupted { signo, .. } => u8::try_from(128 + signo).unwrap_or(1),
            _ => 1,
        }
    }

    pub(crate) fn zenoh(what: impl Into<String>, e: impl std::fmt::Display) -> AgentError {
        AgentError::Zenoh {
            what: what.into(),
            message: e.to_string(),
        }
    }
}
