//! `net`: how the agent and the coordinator meet on Zenoh.
//!
//! One place for the session configuration of both ends (agents are clients of the
//! coordinator, which is a router on loopback; multicast scouting and gossip off), for
//! opening a session and reading back the port the router bound, and for the
//! publication settings every sample and status uses (reliable `Block`, express unless
//! batched, one priority so an agent's samples and status stay in order), and for who
//! may join: user and password, access control, TLS (`tls.rs`). The protocol itself
//! lives in `wire` and `wire::keys`; this crate only moves bytes.

mod config;
mod error;
mod runtime;
mod session;
mod settings;
mod tls;

pub use config::{
    client_config, client_config_tls, client_config_with, read_access_control, read_credentials,
    router_config, Credentials, RouterOptions, AGENT_ZENOH_RUNTIME, LEASE_MS,
};
pub use error::NetError;
pub use runtime::{block_on, runtime};
pub use session::{
    bound_endpoint, declare_publisher, declare_publisher_with, open, session_source,
    session_source_info, source_info, source_of, unix_ns, Sender, PRIORITY,
};
pub use tls::{Identity, Tls};
