//! Opening a session, reading back the router's bound locator, and the one way this
//! project publishes (reliable, express, one priority for an agent's samples and
//! status so that their order holds on the link).

use std::time::{SystemTime, UNIX_EPOCH};

use zenoh::qos::{CongestionControl, Priority};
use zenoh::sample::SourceInfo;

use crate::NetError;

/// The priority of every sample, status and control message. One priority keeps an
/// agent's samples and its status in publication order at the coordinator (zenoh
/// keeps FIFO per link and priority only).
pub const PRIORITY: Priority = Priority::Data;

/// Opens a session with `config`.
pub async fn open(config: zenoh::Config) -> Result<zenoh::Session, NetError> {
    zenoh::open(config)
        .await
        .map_err(|e| NetError::Open(e.to_string()))
}

/// The endpoint a router session listens on, e.g. `tcp/127.0.0.1:40123` (the actual
/// port when it was asked to listen on port 0); TCP first, else the first locator.
pub async fn bound_endpoint(session: &zenoh::Session) -> Result<String, NetError> {
    let locators: Vec<String> = session
        .info()
        .locators()
        .await
        .iter()
        .map(|l| l.to_string())
        .collect();
    locators
        .iter()
        .find(|l| l.starts_with("tcp/"))
        .or_else(|| locators.first())
        .cloned()
        .ok_or(NetError::NoLocator)
}

/// A publisher on `key` with the project's settings: `Block` (never drop a sample),
/// express (no batching delay), [`PRIORITY`].
pub async fn declare_publisher(
    session: &zenoh::Session,
    key: String,
) -> Result<zenoh::pubsub::Publisher<'static>, NetError> {
    declare_publisher_with(session, key, true).await
}

/// [`declare_publisher`], batched unless `express`. A non-express put goes into the
/// link's current batch, which zenoh's TX task sends when it next runs: at once on an
/// idle link, and on a busy one (back-pressure) together with the puts after it, up to
/// zenoh's batching time limit (1 ms). An express put sends the current batch, itself
/// included, at once; puts made on the TX task's own thread before it runs share one
/// write either way.
pub async fn declare_publisher_with(
    session: &zenoh::Session,
    key: String,
    express: bool,
) -> Result<zenoh::pubsub::Publisher<'static>, NetError> {
    session
        .declare_publisher(key.clone())
        .congestion_control(CongestionControl::Block)
        .express(express)
        .priority(PRIORITY)
        .await
        .map_err(|e| NetError::Declare {
            what: "a publisher",
            key,
            message: e.to_string(),
        })
}

/// A sender on one key with the project's settings, without a declared publisher.
///
/// Why not a `Publisher`: a declared publisher sends the router an interest in the
/// subscribers of its key (for write-side filtering), and the router checks every
/// interest of every session against each new subscriber. A thousand agents with two
/// publishers and thirteen subscribers each made that about 4·10⁷ key matches at
/// start-up, during which the router read no link and leases expired (the agents'
/// samples go out on a `Sender`; their status stays on a publisher, whose route the
/// router caches). The key is
/// declared (a numeric id on the wire, as a publisher's), which costs no interest.
#[derive(Debug, Clone)]
pub struct Sender {
    session: zenoh::Session,
    key: zenoh::key_expr::KeyExpr<'static>,
    express: bool,
    /// The session's entity id, for the source info of every put.
    source: zenoh::session::EntityGlobalId,
}

impl Sender {
    /// Declares `key` on `session`; puts are `Block`, [`PRIORITY`], express unless
    /// `express` is false (see [`declare_publisher_with`] for batching).
    pub async fn declare(
        session: &zenoh::Session,
        key: String,
        express: bool,
    ) -> Result<Sender, NetError> {
        let declared =
            session
                .declare_keyexpr(key.clone())
                .await
                .map_err(|e| NetError::Declare {
                    what: "a key expression",
                    key,
                    message: e.to_string(),
                })?;
        Ok(Sender {
            session: session.clone(),
            key: declared,
            express,
            source: session.id(),
        })
    }

    /// The same declared key, with puts express or not.
    pub fn with_express(&self, express: bool) -> Sender {
        Sender {
            express,
            ..self.clone()
        }
    }

    /// Publishes `bytes` now (synchronous: callable from inside a Zenoh callback),
    /// with the session's source info and sequence number `sn`.
    pub fn put_now(&self, bytes: Vec<u8>, sn: u32) -> Result<(), zenoh::Error> {
        use zenoh::Wait;
        self.session
            .put(&self.key, bytes)
            .congestion_control(CongestionControl::Block)
            .express(self.express)
            .priority(PRIORITY)
            .source_info(SourceInfo::new(self.source, sn))
            .wait()
    }
}

/// Wall clock in ns since the Unix epoch (0 if the clock is before 1970).
pub fn unix_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
        .unwrap_or(0)
}

/// The source info every put of this project carries: the publisher's id (whose
/// session Zenoh id tells receivers who published) and a sequence number. Declared
/// by the publisher itself: zenoh does not check it (see `wire::members`).
pub fn source_info(publisher: &zenoh::pubsub::Publisher<'_>, sn: u32) -> SourceInfo {
    SourceInfo::new(publisher.id(), sn)
}

/// The source info of a session's own queries and replies.
pub fn session_source_info(session: &zenoh::Session) -> SourceInfo {
    SourceInfo::new(session.id(), 0)
}

/// The Zenoh id (16 bytes) of the session that published `sample`, as its source
/// info declares; `None` without source info.
pub fn source_of(sample: &zenoh::sample::Sample) -> Option<[u8; 16]> {
    sample
        .source_info()
        .map(|i| i.source_id().zid().to_le_bytes())
}

/// The Zenoh id (16 bytes) of `session`.
pub fn session_source(session: &zenoh::Session) -> [u8; 16] {
    session.zid().to_le_bytes()
}
