//! The public face: bind a listener, advertise channels, publish messages, shut
//! down. The HTTP side (axum) only upgrades connections to WebSockets speaking
//! `foxglove.websocket.v1` and hands them to `client::serve`; everything runs as
//! tasks on the caller's tokio runtime.

use std::net::{SocketAddr, TcpListener as StdListener, ToSocketAddrs};
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use axum::extract::ws::rejection::WebSocketUpgradeRejection;
use axum::extract::ws::WebSocketUpgrade;
use axum::extract::{ConnectInfo, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Router;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;

use crate::client;
use crate::error::Error;
use crate::hub::{Hub, Stats};
use crate::protocol::{self, Channel, ChannelId, SUBPROTOCOL};
use crate::schemas::Schema;

/// Largest message a client may send (its subscriptions are small).
const MAX_CLIENT_MESSAGE: usize = 1 << 20;

/// How long `shutdown` waits for the connections to close.
const SHUTDOWN_TIMEOUT: Duration = Duration::from_secs(3);

/// How a server is set up.
#[derive(Debug, Clone)]
pub struct Options {
    /// The name `serverInfo` gives (the Foxglove app shows it).
    pub name: String,
    /// Frames each client may have waiting; past that, new frames for it are
    /// dropped (and counted in `Stats::dropped`).
    pub queue: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            name: "affine-swarm".into(),
            queue: 1024,
        }
    }
}

/// A running Foxglove WebSocket server. Share it behind an `Arc` to publish from
/// several tasks; dropping it (or `shutdown`) stops it.
pub struct Server {
    hub: Arc<Hub>,
    addr: SocketAddr,
    stop: Mutex<Option<oneshot::Sender<()>>>,
    task: Mutex<Option<JoinHandle<()>>>,
}

impl Server {
    /// Listens on `addr` (`HOST:PORT`; port 0 picks one) with the default options.
    /// Must be called inside a tokio runtime; the server's tasks run on it.
    pub fn bind(addr: &str) -> Result<Server, Error> {
        Server::bind_with(addr, Options::default())
    }

    /// Listens on `addr` with `options`.
    pub fn bind_with(addr: &str, options: Options) -> Result<Server, Error> {
        let runtime = tokio::runtime::Handle::try_current().map_err(|_| Error::NoRuntime)?;
        let listener = listen(addr)?;
        let local = listener
            .local_addr()
            .map_err(|source| bind_error(addr, source))?;
        let _guard = runtime.enter();
        let listener = tokio::net::TcpListener::from_std(listener)
            .map_err(|source| bind_error(addr, source))?;

        let hub = Arc::new(Hub::new(options.queue));
        let session = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap_or_default()
            .as_nanos();
        let info: Arc<str> = protocol::server_info(&options.name, &session.to_string()).into();
        let app = Router::new().fallback(upgrade).with_state(Shared {
            hub: hub.clone(),
            info,
        });
        let (stop_tx, stop_rx) = oneshot::channel::<()>();
        let serve = axum::serve(
            listener,
            app.into_make_service_with_connect_info::<SocketAddr>(),
        )
        .with_graceful_shutdown(async {
            let _ = stop_rx.await;
        });
        let task = runtime.spawn(async move {
            if let Err(e) = serve.await {
                tracing::warn!("foxglove server stopped: {e}");
            }
        });
        tracing::info!("foxglove: serving ws://{local}");
        Ok(Server {
            hub,
            addr: local,
            stop: Mutex::new(Some(stop_tx)),
            task: Mutex::new(Some(task)),
        })
    }

    /// The address listened on (with the port chosen, when 0 was asked for).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The URL to open in the Foxglove app, `ws://HOST:PORT`.
    pub fn url(&self) -> String {
        format!("ws://{}", self.addr)
    }

    /// Advertises a channel of JSON messages (to the clients connected now and to
    /// every later one). `schema_encoding` is `jsonschema` for JSON schemas.
    pub fn advertise(
        &self,
        topic: &str,
        schema_name: &str,
        schema_encoding: &str,
        schema: &str,
    ) -> ChannelId {
        self.hub.advertise(Channel {
            id: 0,
            topic: topic.into(),
            encoding: "json".into(),
            schema_name: schema_name.into(),
            schema: schema.into(),
            schema_encoding: schema_encoding.into(),
        })
    }

    /// Advertises a channel of JSON messages of one of `crate::schemas`.
    pub fn advertise_schema(&self, topic: &str, schema: &Schema) -> ChannelId {
        self.advertise(topic, schema.name, schema.encoding, &schema.data)
    }

    /// Withdraws a channel (its subscriptions end); false if there was none.
    pub fn unadvertise(&self, channel: ChannelId) -> bool {
        self.hub.unadvertise(channel)
    }

    /// Sends one message (`payload`, JSON) with log time `log_ns` (nanoseconds) to
    /// every subscriber of `channel`. Never blocks nor waits: a subscriber whose
    /// queue is full misses it (counted in `Stats::dropped`). Nothing happens for a
    /// channel not advertised, or one nobody subscribes to.
    pub fn publish(&self, channel: ChannelId, log_ns: u64, payload: &[u8]) {
        self.hub.publish(channel, log_ns, payload);
    }

    /// The counters so far.
    pub fn stats(&self) -> Stats {
        self.hub.stats()
    }

    /// Stops listening, closes every connection (waiting up to a few seconds for
    /// them) and returns. Later `publish`es do nothing; calling it again is harmless.
    pub async fn shutdown(&self) {
        self.stop_now();
        let task = self.task.lock().unwrap_or_else(|e| e.into_inner()).take();
        let deadline = tokio::time::Instant::now() + SHUTDOWN_TIMEOUT;
        if let Some(task) = task {
            if tokio::time::timeout_at(deadline, task).await.is_err() {
                tracing::warn!("foxglove: the listener did not stop in time");
            }
        }
        while self.hub.live() > 0 && tokio::time::Instant::now() < deadline {
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }

    fn stop_now(&self) {
        self.hub.close();
        if let Some(stop) = self.stop.lock().unwrap_or_else(|e| e.into_inner()).take() {
            let _ = stop.send(());
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.stop_now();
    }
}

fn bind_error(addr: &str, source: std::io::Error) -> Error {
    Error::Bind {
        addr: addr.into(),
        source,
    }
}

/// Binds the first of `addr`'s addresses that can be bound.
fn listen(addr: &str) -> Result<StdListener, Error> {
    let bad = |reason: String| Error::Address {
        addr: addr.into(),
        reason,
    };
    let addrs: Vec<SocketAddr> = addr
        .to_socket_addrs()
        .map_err(|e| bad(e.to_string()))?
        .collect();
    let mut last = None;
    for a in &addrs {
        match StdListener::bind(a) {
            Ok(l) => {
                l.set_nonblocking(true)
                    .map_err(|source| bind_error(addr, source))?;
                return Ok(l);
            }
            Err(e) => last = Some(e),
        }
    }
    Err(match last {
        Some(source) => bind_error(addr, source),
        None => bad("it resolves to no address".into()),
    })
}

#[derive(Clone)]
struct Shared {
    hub: Arc<Hub>,
    info: Arc<str>,
}

/// Every request: a WebSocket upgrade asking for `foxglove.websocket.v1`, or a
/// plain-text refusal saying what this is.
async fn upgrade(
    State(shared): State<Shared>,
    ConnectInfo(peer): ConnectInfo<SocketAddr>,
    headers: HeaderMap,
    ws: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> Response {
    let Ok(ws) = ws else {
        let text = "this is a Foxglove WebSocket server: open it in the Foxglove app (ws://…)\n";
        return (StatusCode::UPGRADE_REQUIRED, text).into_response();
    };
    let asks = headers
        .get_all(header::SEC_WEBSOCKET_PROTOCOL)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|p| p.trim() == SUBPROTOCOL);
    if !asks {
        let text = format!("a client must ask for the WebSocket subprotocol {SUBPROTOCOL}\n");
        return (StatusCode::BAD_REQUEST, text).into_response();
    }
    let Shared { hub, info } = shared;
    ws.protocols([SUBPROTOCOL])
        .max_message_size(MAX_CLIENT_MESSAGE)
        .on_failed_upgrade(move |e| tracing::warn!(%peer, "foxglove: upgrade failed: {e}"))
        .on_upgrade(move |socket| client::serve(socket, hub, peer, info))
}
