//! `--record FILE.mcap` and `coordinator export`: the coordinator's side of an MCAP
//! recording (the file format itself is the `record` crate's).
//!
//! Why this exists: `run` (live, [`live`]), `simulate` ([`in_process`]) and
//! `export` all make the same file; the file names, the metadata and the check that
//! the file can be written (`files.rs`) and the decoded channels written from a row
//! of states ([`frames`]) are shared under here, so that the commands stay thin and
//! the engine only holds a tap.
//!
//! Layout: **one file per plan**. With one plan the file is FILE itself; with several
//! (`--scenario all`, a chain) the plan's name goes before the extension:
//! `run.mcap` → `run.nominal.mcap`, `run.rotation.mcap`, …
//!
//! Time: log time is the run's time from a fixed epoch — lockstep and `simulate`:
//! k·dt from 0 (virtual); real time: the Unix wall clock (a sample's when the
//! coordinator received it, a trace row's the run's start plus k·dt/speedup).
//! Publish time is the sample's `sent_unix_ns` (in `simulate`, the log time).

mod export;
mod files;
pub mod frames;
pub mod in_process;
pub mod live;

pub use export::export_dir;
pub use files::{check_writable, instant_ns, meta, plan_path, INITIAL_NOTE, RECORD_HELP};
