//! One client's connection: sends `serverInfo`, then in one loop the channels'
//! `advertise`s, the frames of its subscriptions and the answers to what it sends,
//! until the client leaves or the server lets it go.
//!
//! The loop is the only writer on the socket, and a write that waits (a client
//! that does not read) holds up this client alone: the publisher only ever fills
//! this client's bounded queue, which then drops frames.

use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use axum::extract::ws::{close_code, CloseFrame, Message, WebSocket};

use crate::hub::{Connection, Hub};
use crate::protocol::{self, ChannelId, ClientOp, Level, SubscriptionId};

/// How long a closing handshake may take before the socket is simply dropped.
const CLOSE_TIMEOUT: Duration = Duration::from_secs(1);

/// Why a connection ended.
enum End {
    /// The client closed it or went away.
    Client,
    /// The server let it go (shutdown, or too far behind).
    Server,
}

/// Disconnects from the hub however the connection task ends.
struct Registered<'a> {
    hub: &'a Hub,
    id: u64,
}

impl Drop for Registered<'_> {
    fn drop(&mut self) {
        self.hub.disconnect(self.id);
    }
}

/// Serves one upgraded connection to its end.
pub async fn serve(mut socket: WebSocket, hub: Arc<Hub>, peer: SocketAddr, info: Arc<str>) {
    let Some(mut conn) = hub.connect() else {
        let _ = tokio::time::timeout(CLOSE_TIMEOUT, socket.send(close(close_code::AWAY))).await;
        return;
    };
    let _registered = Registered {
        hub: &hub,
        id: conn.id,
    };
    tracing::info!(client = conn.id, %peer, "foxglove: client connected");
    let end = run(&mut socket, &hub, &mut conn, &info).await;
    let dropped = conn.dropped.load(Ordering::Relaxed);
    match end {
        Ok(End::Client) => {
            tracing::info!(client = conn.id, %peer, dropped, "foxglove: client left");
        }
        Ok(End::Server) => {
            let _ = tokio::time::timeout(CLOSE_TIMEOUT, socket.send(close(close_code::AWAY))).await;
            tracing::info!(client = conn.id, %peer, dropped, "foxglove: client let go");
        }
        Err(e) => {
            tracing::warn!(client = conn.id, %peer, dropped, "foxglove: connection failed: {e}");
        }
    }
}

fn close(code: u16) -> Message {
    Message::Close(Some(CloseFrame {
        code,
        reason: "server closing".into(),
    }))
}

async fn run(
    socket: &mut WebSocket,
    hub: &Hub,
    conn: &mut Connection,
    info: &str,
) -> Result<End, axum::Error> {
    // Subscriptions of this client: id → channel.
    let mut subs: HashMap<SubscriptionId, ChannelId> = HashMap::new();
    let mut out = Some(Message::Text(info.into()));
    loop {
        if let Some(message) = out.take() {
            let binary = matches!(message, Message::Binary(_));
            tokio::select! {
                biased;
                _ = conn.stop.changed() => return Ok(End::Server),
                sent = socket.send(message) => sent?,
            }
            if binary {
                hub.count_sent();
            }
        }
        out = tokio::select! {
            biased;
            _ = conn.stop.changed() => return Ok(End::Server),
            Some(text) = conn.control.recv() => Some(Message::Text(text.into())),
            incoming = socket.recv() => match incoming {
                None => return Ok(End::Client),
                Some(Err(e)) => return Err(e),
                Some(Ok(Message::Close(_))) => return Ok(End::Client),
                Some(Ok(message)) => answer(message, hub, conn.id, &mut subs),
            },
            Some(d) = conn.data.recv() => {
                // A frame queued before an unsubscribe is not sent after it.
                (subs.get(&d.subscription) == Some(&d.channel)).then(|| {
                    let frame = protocol::message_data(d.subscription, d.log_ns, &d.payload);
                    Message::Binary(frame.into())
                })
            }
        };
    }
}

/// The answer to one message from the client, if any (a `status` when refused).
fn answer(
    message: Message,
    hub: &Hub,
    client: u64,
    subs: &mut HashMap<SubscriptionId, ChannelId>,
) -> Option<Message> {
    let status = |level, text: String| {
        tracing::debug!(client, "foxglove: refused a client message: {text}");
        Some(Message::Text(protocol::status(level, &text).into()))
    };
    let text = match message {
        Message::Text(text) => text,
        Message::Binary(_) => {
            let why = "binary messages are not accepted: this server advertises no clientPublish";
            return status(Level::Error, why.into());
        }
        // Pings are answered by the WebSocket layer itself.
        _ => return None,
    };
    let mut problems = Vec::new();
    match protocol::parse_client(text.as_str()) {
        Err(refusal) => return status(refusal.level, refusal.message),
        Ok(ClientOp::Subscribe(list)) => {
            for s in list {
                if subs.contains_key(&s.id) {
                    problems.push(format!(
                        "subscribe: subscription id {} is already in use",
                        s.id
                    ));
                    continue;
                }
                match hub.subscribe(client, s.id, s.channel_id) {
                    Ok(()) => {
                        subs.insert(s.id, s.channel_id);
                    }
                    Err(why) => problems.push(why),
                }
            }
        }
        Ok(ClientOp::Unsubscribe(ids)) => {
            for id in ids {
                match subs.remove(&id) {
                    Some(channel) => hub.unsubscribe(client, id, channel),
                    None => problems.push(format!("unsubscribe: no subscription {id}")),
                }
            }
        }
    }
    if problems.is_empty() {
        None
    } else {
        status(Level::Error, problems.join("; "))
    }
}
