//! A small Foxglove WebSocket server (`foxglove.websocket.v1`) for watching the
//! swarm live in the Foxglove app: channels of JSON messages, advertised to every
//! client, sent to those that subscribe. Publishing never blocks nor waits: each
//! client has a bounded queue, and a slow client misses frames (counted) while
//! the publisher goes on.
//!
//! ```no_run
//! # async fn demo() -> Result<(), foxglove_live::Error> {
//! use foxglove_live::{scene, schemas, Server};
//! let server = Server::bind("127.0.0.1:0")?;
//! println!("open {} in Foxglove", server.url());
//! let positions = server.advertise_schema("/positions", &schemas::scene_update());
//! let update = scene::points("agent-", "world", scene::Time::from_ns(0),
//!     &[scene::Vector3::from_slice(&[1.0, 2.0])], 0.2, scene::Color::rgba(0.2, 0.4, 1.0, 1.0));
//! server.publish(positions, 0, &scene::to_json(&update));
//! server.shutdown().await;
//! # Ok(()) }
//! ```
//!
//! `server.rs` binds and is the API, `client.rs` serves one connection, `hub.rs`
//! holds what they share, `protocol.rs` is the wire format; `schemas.rs` and
//! `scene.rs` are the channels' schemas and messages.

mod client;
pub mod error;
mod hub;
pub mod protocol;
pub mod scene;
pub mod schemas;
mod server;

pub use error::Error;
pub use hub::Stats;
pub use protocol::{ChannelId, SubscriptionId, SUBPROTOCOL};
pub use schemas::Schema;
pub use server::{Options, Server};
