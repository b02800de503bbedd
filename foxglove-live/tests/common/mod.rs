//! A Foxglove WebSocket client for the tests: connects with the subprotocol and
//! reads the server's messages with a deadline on every wait.

#![allow(dead_code)]

use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use serde_json::Value;
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::HeaderValue;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

pub type Ws = WebSocketStream<MaybeTlsStream<TcpStream>>;

/// The longest any single wait of a test may take.
pub const DEADLINE: Duration = Duration::from_secs(10);

/// Connects to `url` asking for `foxglove.websocket.v1`; checks the server agreed.
pub async fn connect(url: &str) -> Ws {
    let mut request = url.into_client_request().unwrap();
    request.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        HeaderValue::from_static("foxglove.websocket.v1"),
    );
    let (ws, response) = tokio::time::timeout(DEADLINE, tokio_tungstenite::connect_async(request))
        .await
        .expect("connect timed out")
        .expect("connect failed");
    let protocol = response.headers().get("sec-websocket-protocol").unwrap();
    assert_eq!(protocol, "foxglove.websocket.v1");
    ws
}

/// The next data message (text or binary), or `None` when the connection ended.
pub async fn next(ws: &mut Ws) -> Option<Message> {
    loop {
        let m = tokio::time::timeout(DEADLINE, ws.next())
            .await
            .expect("no message before the deadline");
        match m {
            None | Some(Err(_)) | Some(Ok(Message::Close(_))) => return None,
            Some(Ok(m @ (Message::Text(_) | Message::Binary(_)))) => return Some(m),
            Some(Ok(_)) => continue,
        }
    }
}

/// The next text message, as JSON; panics on a binary one.
pub async fn next_json(ws: &mut Ws) -> Value {
    match next(ws).await {
        Some(Message::Text(t)) => serde_json::from_str(t.as_str()).unwrap(),
        other => panic!("expected a text message, got {other:?}"),
    }
}

/// The next text message, as JSON, skipping binary frames.
pub async fn next_json_skipping_data(ws: &mut Ws) -> Value {
    loop {
        match next(ws).await {
            Some(Message::Text(t)) => return serde_json::from_str(t.as_str()).unwrap(),
            Some(_) => continue,
            None => panic!("connection ended"),
        }
    }
}

/// A decoded `messageData` frame.
#[derive(Debug)]
pub struct Frame {
    pub subscription: u32,
    pub log_ns: u64,
    pub payload: Vec<u8>,
}

/// The next binary frame, skipping text messages.
pub async fn next_frame(ws: &mut Ws) -> Frame {
    loop {
        match next(ws).await {
            Some(Message::Binary(b)) => {
                assert!(b.len() >= 13, "frame of {} bytes", b.len());
                assert_eq!(b[0], 0x01, "opcode");
                return Frame {
                    subscription: u32::from_le_bytes(b[1..5].try_into().unwrap()),
                    log_ns: u64::from_le_bytes(b[5..13].try_into().unwrap()),
                    payload: b[13..].to_vec(),
                };
            }
            Some(_) => continue,
            None => panic!("connection ended while waiting for a frame"),
        }
    }
}

/// Sends a text message.
pub async fn send_text(ws: &mut Ws, text: &str) {
    tokio::time::timeout(DEADLINE, ws.send(Message::Text(text.into())))
        .await
        .unwrap()
        .unwrap();
}

/// Subscribes `subscription` to `channel`.
pub async fn subscribe(ws: &mut Ws, subscription: u32, channel: u64) {
    let m = serde_json::json!({
        "op": "subscribe",
        "subscriptions": [{ "id": subscription, "channelId": channel }],
    });
    send_text(ws, &m.to_string()).await;
}

/// The `serverInfo` then the `advertise` every client gets first; the channels.
pub async fn handshake(ws: &mut Ws) -> Vec<Value> {
    let info = next_json(ws).await;
    assert_eq!(info["op"], "serverInfo", "{info}");
    let adv = next_json(ws).await;
    assert_eq!(adv["op"], "advertise", "{adv}");
    adv["channels"].as_array().unwrap().clone()
}

/// Waits (with the deadline) until `cond` holds, checking every few milliseconds.
pub async fn until(mut cond: impl FnMut() -> bool) {
    tokio::time::timeout(DEADLINE, async {
        while !cond() {
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
    })
    .await
    .expect("condition not met before the deadline");
}
