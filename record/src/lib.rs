//! `record`: a run of affine-swarm as an MCAP file.
//!
//! placeholder
pub mod error;
pub mod export;
pub mod meta;
pub mod read;
mod recording;
mod scene;
pub mod schemas;
mod writer;

pub use error::RecordError;
pub use meta::{Point, RecordMeta, RecordStats, StateRow};
pub use recording::{RecordOptions, Recorder, Recording};
pub use writer::Sink;
