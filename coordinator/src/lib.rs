//! The coordinator: spawns a swarm of agent processes from a scenario file, supplies
//! the leader targets, paces or starts the run, counts the traffic on the wire and
//! writes the report. It also runs the in-process reference (`simulate`), prints the
//! design (`design`), attaches to a running swarm (`monitor`) and writes generated
//! scenario files (`generate`) and compares the triggering rules (`compare`).

pub mod compare;
pub mod design_cmd;
pub mod engine;
pub mod figures;
pub mod generate_cmd;
pub mod host;
pub mod linear_plant;
pub mod monitor;
pub mod network_args;
pub mod output;
pub mod process;
pub mod progress;
pub mod replay_cmd;
pub mod simulate;
pub mod tolerance;
pub mod web;
