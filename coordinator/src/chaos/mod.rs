//! `coordinator chaos`: a real-time swarm under restarts, struck by seeded faults at
//! random times — SIGKILL of an agent, SIGSTOP/SIGCONT shorter than the hang timeout,
//! SIGSTOP longer than it, loss bursts on the channel model, and over host daemons in
//! network namespaces (`--hosts-netns`) a host's link down and up, a host daemon
//! killed and started again — with every fault, its detection and the agent's (or
//! host's) return written to `chaos.json`, and end checks that nothing was lost and
//! nothing left behind.
//!
//! `spec.rs` parses `--faults`, `schedule.rs` plans them from the seed, `inject.rs`
//! strikes them and files the engine's reactions (through `engine::Observer`),
//! `channel.rs` puts the loss bursts in the channel model and checks what the links
//! lost, `memory.rs` samples every process's resident memory and judges it flat,
//! `checks.rs` judges the run, `record.rs` is `chaos.json`'s shape, `os.rs` the
//! signals and `/proc`, `lan.rs` the namespaces, `daemons.rs` the host daemons,
//! `drive.rs` runs it all.

mod channel;
mod checks;
mod daemons;
mod drive;
mod inject;
mod lan;
mod leftovers;
mod memory;
mod os;
mod record;
mod schedule;
mod spec;

pub use checks::{DETECT_SLACK, MEMORY_BASE_KIB, MEMORY_PER_SAMPLE_B};
pub use drive::{plan_faults, run, ChaosOptions, Outcome, COOLDOWN, WARMUP};
pub use record::{ChaosReport, Check, FaultRecord};
pub use spec::{check_hosts, parse_faults, FaultKind, FaultRate, SpecError};
