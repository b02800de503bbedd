//! `report`: what a run leaves, in the same shape for every mode.
//!
//! `shape` is `report.json` (errors, events per agent, the wire figures of `run`, the
//! channel model's counts, whether the formation formed), `assemble` builds it from
//! the agents' outcomes, `formed` judges convergence (`--tolerance`, t_ε), `table`
//! prints the event table, `hosts` the latency per host pair, `pace` whether a
//! real-time run kept its rate, `traces` reads the agents' CSV traces back and
//! merges them.

pub mod assemble;
pub mod formed;
pub mod hosts;
pub mod pace;
pub mod shape;
pub mod table;
pub mod traces;

pub use assemble::build_report;
pub use control::reference::AgentOutcome;
pub use formed::{diameter, max_error, targets_at, Formed, Tracker, DEFAULT_TOLERANCE};
pub use hosts::{host_pair_latency, HostPairLatency};
pub use pace::{pace_line, Pace, PaceWindow};
pub use shape::{
    AgentNetwork, AgentReport, AgentWire, ControlTotals, Errors, LinearComparison, NetworkSummary,
    Report,
};
pub use table::{event_table, formed_line, network_line};
pub use traces::{merge_agent_csvs, read_csv, TraceReadError};
