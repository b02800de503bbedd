//! The coordinator: spawns a swarm of agent processes from a scenario file, supplies
//! the leader targets, paces or starts the run, counts the traffic on the wire and
//! writes the report. It also runs the in-process reference (`simulate`), prints the
//! design (`design`), attaches to a running swarm (`monitor`), writes generated
//! scenario files (`generate`), compares the triggering rules (`compare`), carries
//! agents onto other machines (`host`) and replays a finished run (`replay`).
//!
//! `cmd` holds the subcommands (one file each, thin); the libraries under them:
//! `engine` (a run over agent processes), `in_process` (the reference run),
//! `compare`, `monitor`, `web` (the live view), `foxglove` (the live view in the
//! Foxglove app), `host` (the daemon), `figures`,
//! `output` (what a run leaves on disk), `scenario` (a scenario made ready), and
//! `process` (children and signals), `chaos` (faults on purpose).

pub mod chaos;
pub mod cmd;
pub mod compare;
pub mod engine;
pub mod figures;
pub mod foxglove;
pub mod host;
pub mod in_process;
pub mod monitor;
pub mod output;
pub mod process;
pub mod progress;
pub mod recording;
pub mod scenario;
pub mod web;
