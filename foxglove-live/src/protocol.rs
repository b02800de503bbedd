//! The Foxglove WebSocket protocol (`foxglove.websocket.v1`) as far as this server
//! speaks it: the JSON text messages it sends (`serverInfo`, `status`, `advertise`,
//! `unadvertise`), the ones it understands from a client (`subscribe`,
//! `unsubscribe`), and the binary `messageData` frame. Plain data and pure
//! functions, no sockets: the connection task and the tests share them.

use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The WebSocket subprotocol a client must ask for.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";

/// Binary opcode of a server's `messageData` frame.
pub const OP_MESSAGE_DATA: u8 = 0x01;

/// Bytes before the payload in a `messageData` frame: opcode, subscription id (u32
/// LE), log time (u64 LE, nanoseconds).
pub const MESSAGE_DATA_HEADER: usize = 1 + 4 + 8;

/// A channel's id, chosen by the server, unique for the server's life.
pub type ChannelId = u32;

/// A subscription's id, chosen by the client, unique per connection.
pub type SubscriptionId = u32;

/// Severity of a `status` message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    Info = 0,
    Warning = 1,
    Error = 2,
}

/// One channel as `advertise` describes it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Channel {
    pub id: ChannelId,
    pub topic: String,
    /// Encoding of the messages (`json` here).
    pub encoding: String,
    pub schema_name: String,
    /// The schema itself, as text.
    pub schema: String,
    /// `jsonschema` for JSON channels.
    pub schema_encoding: String,
}

/// `serverInfo`, the first message on every connection. No capabilities: this
/// server only publishes.
pub fn server_info(name: &str, session_id: &str) -> String {
    serde_json::json!({
        "op": "serverInfo",
        "name": name,
        "capabilities": [],
        "supportedEncodings": [],
        "metadata": {},
        "sessionId": session_id,
    })
    .to_string()
}

/// `advertise` of some channels.
pub fn advertise<'a>(channels: impl IntoIterator<Item = &'a Channel>) -> String {
    let channels: Vec<&Channel> = channels.into_iter().collect();
    serde_json::json!({ "op": "advertise", "channels": channels }).to_string()
}

/// `unadvertise` of some channels.
pub fn unadvertise(ids: &[ChannelId]) -> String {
    serde_json::json!({ "op": "unadvertise", "channelIds": ids }).to_string()
}

/// A `status` message.
pub fn status(level: Level, message: &str) -> String {
    serde_json::json!({ "op": "status", "level": level as u8, "message": message }).to_string()
}

/// The binary `messageData` frame for one subscription.
pub fn message_data(subscription: SubscriptionId, log_ns: u64, payload: &[u8]) -> Vec<u8> {
    let mut frame = Vec::with_capacity(MESSAGE_DATA_HEADER + payload.len());
    frame.push(OP_MESSAGE_DATA);
    frame.extend_from_slice(&subscription.to_le_bytes());
    frame.extend_from_slice(&log_ns.to_le_bytes());
    frame.extend_from_slice(payload);
    frame
}

/// One subscription a client asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Subscription {
    pub id: SubscriptionId,
    pub channel_id: ChannelId,
}

/// What a client's text message asks for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ClientOp {
    Subscribe(Vec<Subscription>),
    Unsubscribe(Vec<SubscriptionId>),
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct SubscribeMsg {
    subscriptions: Vec<Subscription>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct UnsubscribeMsg {
    subscription_ids: Vec<SubscriptionId>,
}

/// Operations of the protocol that this server does not offer (it advertises no
/// capability for them); a client sending one gets a warning, not an error.
const UNSUPPORTED_OPS: &[&str] = &[
    "advertise",
    "unadvertise",
    "getParameters",
    "setParameters",
    "subscribeParameterUpdates",
    "unsubscribeParameterUpdates",
    "subscribeConnectionGraph",
    "unsubscribeConnectionGraph",
    "fetchAsset",
];

/// Why a client's message was refused: the text of the `status` sent back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Refusal {
    pub level: Level,
    pub message: String,
}

impl Refusal {
    fn error(message: String) -> Self {
        Refusal {
            level: Level::Error,
            message,
        }
    }
}

/// Reads a client's text message.
pub fn parse_client(text: &str) -> Result<ClientOp, Refusal> {
    let value: Value = serde_json::from_str(text)
        .map_err(|e| Refusal::error(format!("message is not JSON: {e}")))?;
    let op = match value.get("op") {
        Some(Value::String(op)) => op.clone(),
        Some(_) => return Err(Refusal::error("\"op\" is not a string".into())),
        None => return Err(Refusal::error("message has no \"op\"".into())),
    };
    let fields = |e: serde_json::Error| Refusal::error(format!("{op}: {e}"));
    match op.as_str() {
        "subscribe" => {
            let m: SubscribeMsg = serde_json::from_value(value).map_err(fields)?;
            Ok(ClientOp::Subscribe(m.subscriptions))
        }
        "unsubscribe" => {
            let m: UnsubscribeMsg = serde_json::from_value(value).map_err(fields)?;
            Ok(ClientOp::Unsubscribe(m.subscription_ids))
        }
        other if UNSUPPORTED_OPS.contains(&other) => Err(Refusal {
            level: Level::Warning,
            message: format!("{other}: not supported by this server (it only publishes)"),
        }),
        other => Err(Refusal::error(format!("unknown op {other:?}"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn message_data_layout() {
        let f = message_data(7, 0x0102_0304_0506_0708, b"{}");
        assert_eq!(f[0], 1);
        assert_eq!(&f[1..5], &7u32.to_le_bytes());
        assert_eq!(&f[5..13], &0x0102_0304_0506_0708u64.to_le_bytes());
        assert_eq!(&f[13..], b"{}");
    }

    #[test]
    fn parses_subscribe_and_unsubscribe() {
        let s = r#"{"op":"subscribe","subscriptions":[{"id":3,"channelId":1}]}"#;
        let sub = Subscription {
            id: 3,
            channel_id: 1,
        };
        assert_eq!(parse_client(s), Ok(ClientOp::Subscribe(vec![sub])));
        let u = r#"{"op":"unsubscribe","subscriptionIds":[3, 4]}"#;
        assert_eq!(parse_client(u), Ok(ClientOp::Unsubscribe(vec![3, 4])));
    }

    #[test]
    fn refuses_garbage_with_a_reason() {
        let e = parse_client("{not json").unwrap_err();
        assert!(e.message.contains("not JSON"), "{}", e.message);
        let e = parse_client(r#"{"op":"frobnicate"}"#).unwrap_err();
        assert!(
            e.message.contains("unknown op \"frobnicate\""),
            "{}",
            e.message
        );
        let e = parse_client(r#"{"op":"subscribe","subscriptions":[{"id":-1}]}"#).unwrap_err();
        assert!(e.message.starts_with("subscribe: "), "{}", e.message);
        let e = parse_client(r#"[1,2]"#).unwrap_err();
        assert!(e.message.contains("no \"op\""), "{}", e.message);
        let e = parse_client(r#"{"op":"getParameters","parameterNames":[]}"#).unwrap_err();
        assert_eq!(e.level, Level::Warning);
    }
}
