//! Typed scenario configuration, validated once.
//!
//! A scenario file (TOML, see `configs/`) is parsed into the raw structs of
//! [`raw`], which deny unknown fields, and then `resolve`d into a [`Swarm`]: every
//! matrix has the right shape, every number is finite, the design (Riccati gains,
//! stress matrix, compensation terms) has been computed, and every target is
//! reachable. Every error names the field that is wrong and the value
//! (`formation.edges[3]: agent 12 does not exist`). Past this point nothing is
//! re-checked: the control core trusts a `Swarm`.

mod draw;
mod error;
mod load;
mod network;
mod outlook;
mod params;
mod parse;
mod placement;
mod plant;
pub mod raw;
mod recovery;
mod resolve;
mod rule;
mod scenarios;
mod stress;
mod swarm;

pub use error::ConfigError;
pub use network::{Network, NetworkOverrides, RawLink, RawNetwork};
pub use placement::{Placement, RawPlacement, LOCAL_HOST};
pub use recovery::{RawRecovery, Recovery};
pub use resolve::resolve;
pub use swarm::{InitialDraw, InitialState, Maneuver, Plan, Scenario, Segment, Swarm, System};
pub use wire::vocab::check_host_name;
pub use wire::{AdaptiveInit, Role, Scheme, TriggerParams};
