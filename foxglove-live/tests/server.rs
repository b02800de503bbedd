//! The server against a real WebSocket client: the handshake, subscribing and
//! receiving frames while the publisher goes on, clients that send garbage, a
//! client that never reads, a port in use, shutting down.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use common::*;
use foxglove_live::{schemas, ChannelId, Error, Options, Server};
use futures_util::SinkExt;
use serde_json::{json, Value};
use tokio_tungstenite::tungstenite::Message;

/// Publishes `{"i": i}` at log time `1000 + i` every millisecond until stopped.
fn publisher(
    server: Arc<Server>,
    channel: ChannelId,
) -> (Arc<AtomicBool>, tokio::task::JoinHandle<u64>) {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let task = tokio::spawn(async move {
        let mut i = 0u64;
        while !flag.load(Ordering::Relaxed) {
            server.publish(channel, 1000 + i, json!({ "i": i }).to_string().as_bytes());
            i += 1;
            tokio::time::sleep(Duration::from_millis(1)).await;
        }
        i
    });
    (stop, task)
}

fn channel_id(channels: &[Value], topic: &str) -> u64 {
    let c = channels
        .iter()
        .find(|c| c["topic"] == topic)
        .unwrap_or_else(|| panic!("no {topic}"));
    c["id"].as_u64().unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_subscriber_receives_frames_while_publishing_goes_on() {
    let server = Arc::new(Server::bind("127.0.0.1:0").unwrap());
    assert!(
        server.url().starts_with("ws://127.0.0.1:"),
        "{}",
        server.url()
    );
    let positions = server.advertise_schema("/positions", &schemas::scene_update());
    let events = server.advertise_schema("/events", &schemas::event());
    let (stop, task) = publisher(server.clone(), positions);

    let mut ws = connect(&server.url()).await;
    let info = next_json(&mut ws).await;
    assert_eq!(info["op"], "serverInfo");
    assert_eq!(info["name"], "affine-swarm");
    assert_eq!(info["capabilities"], json!([]));
    let adv = next_json(&mut ws).await;
    assert_eq!(adv["op"], "advertise");
    let channels = adv["channels"].as_array().unwrap();
    assert_eq!(channels.len(), 2);
    let c = &channels[0];
    assert_eq!(c["id"].as_u64(), Some(positions as u64));
    assert_eq!(
        (c["topic"].as_str(), c["encoding"].as_str()),
        (Some("/positions"), Some("json"))
    );
    assert_eq!(c["schemaName"], "foxglove.SceneUpdate");
    assert_eq!(c["schemaEncoding"], "jsonschema");
    let schema: Value = serde_json::from_str(c["schema"].as_str().unwrap()).unwrap();
    assert_eq!(schema["title"], "foxglove.SceneUpdate");
    assert_eq!(channel_id(channels, "/events"), events as u64);

    subscribe(&mut ws, 42, positions as u64).await;
    let mut last = None;
    for _ in 0..20 {
        let f = next_frame(&mut ws).await;
        assert_eq!(f.subscription, 42);
        let body: Value = serde_json::from_slice(&f.payload).unwrap();
        assert_eq!(
            f.log_ns,
            1000 + body["i"].as_u64().unwrap(),
            "log time matches the payload"
        );
        assert!(last.is_none_or(|l| f.log_ns > l), "frames in order");
        last = Some(f.log_ns);
    }
    assert!(server.stats().sent >= 20);
    assert_eq!(server.stats().subscriptions, 1);

    // A channel advertised later reaches the connected client too.
    let late = server.advertise("/late", "affine_swarm.Late", "jsonschema", "{}");
    let adv = next_json_skipping_data(&mut ws).await;
    assert_eq!(adv["op"], "advertise");
    assert_eq!(
        channel_id(adv["channels"].as_array().unwrap(), "/late"),
        late as u64
    );

    // After unsubscribing, frames stop (those already on the way aside).
    send_text(&mut ws, r#"{"op":"unsubscribe","subscriptionIds":[42]}"#).await;
    until(|| server.stats().subscriptions == 0).await;
    let sent = server.stats().sent;
    tokio::time::sleep(Duration::from_millis(100)).await;
    assert_eq!(
        server.stats().sent,
        sent,
        "no frame sent after the unsubscribe"
    );

    assert!(server.unadvertise(events));
    let un = next_json_skipping_data(&mut ws).await;
    assert_eq!(un, json!({ "op": "unadvertise", "channelIds": [events] }));

    stop.store(true, Ordering::Relaxed);
    let published = tokio::time::timeout(DEADLINE, task).await.unwrap().unwrap();
    assert_eq!(server.stats().published, published);
    tokio::time::timeout(DEADLINE, server.shutdown())
        .await
        .unwrap();
    assert!(
        next(&mut ws).await.is_none(),
        "shutdown closes the connection"
    );
}

/// The `status` answer to a refused message: its level and text.
async fn refusal(ws: &mut Ws) -> (u64, String) {
    let s = next_json_skipping_data(ws).await;
    assert_eq!(s["op"], "status", "{s}");
    (
        s["level"].as_u64().unwrap(),
        s["message"].as_str().unwrap().to_owned(),
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn garbage_gets_a_status_and_the_others_are_served() {
    let server = Arc::new(Server::bind("127.0.0.1:0").unwrap());
    let positions = server.advertise_schema("/positions", &schemas::poses_in_frame());
    let (stop, task) = publisher(server.clone(), positions);

    let mut good = connect(&server.url()).await;
    handshake(&mut good).await;
    subscribe(&mut good, 1, positions as u64).await;
    next_frame(&mut good).await;

    let mut bad = connect(&server.url()).await;
    handshake(&mut bad).await;
    let cases: [(&str, u64, &str); 6] = [
        ("{not json", 2, "not JSON"),
        (r#"{"op":"frobnicate"}"#, 2, "unknown op \"frobnicate\""),
        (
            r#"{"op":"subscribe","subscriptions":"all"}"#,
            2,
            "subscribe: ",
        ),
        (
            r#"{"op":"subscribe","subscriptions":[{"id":1,"channelId":999}]}"#,
            2,
            "no channel 999",
        ),
        (
            r#"{"op":"unsubscribe","subscriptionIds":[5]}"#,
            2,
            "no subscription 5",
        ),
        (
            r#"{"op":"getParameters","parameterNames":[]}"#,
            1,
            "not supported",
        ),
    ];
    for (text, level, says) in cases {
        send_text(&mut bad, text).await;
        let (l, message) = refusal(&mut bad).await;
        assert_eq!(l, level, "{text}: {message}");
        assert!(
            message.contains(says),
            "{text}: {message:?} should say {says:?}"
        );
    }
    bad.send(Message::Binary(vec![0xde, 0xad, 0xbe, 0xef].into()))
        .await
        .unwrap();
    let (l, message) = refusal(&mut bad).await;
    assert_eq!(l, 2);
    assert!(message.contains("binary"), "{message}");

    // Still served: it subscribes properly and gets frames; a reused id is refused.
    subscribe(&mut bad, 7, positions as u64).await;
    assert_eq!(next_frame(&mut bad).await.subscription, 7);
    subscribe(&mut bad, 7, positions as u64).await;
    let (_, message) = refusal(&mut bad).await;
    assert!(message.contains("already in use"), "{message}");

    // A message past the size limit ends that connection, and only that one.
    let huge = format!(r#"{{"op":"subscribe","pad":"{}"}}"#, "x".repeat(2 << 20));
    let _ = bad.send(Message::Text(huge.into())).await;
    tokio::time::timeout(DEADLINE, async { while next(&mut bad).await.is_some() {} })
        .await
        .expect("the oversized client is disconnected");
    until(|| server.stats().clients == 1).await;

    let before = next_frame(&mut good).await.log_ns;
    let after = next_frame(&mut good).await.log_ns;
    assert!(after > before, "the good client keeps receiving");
    assert_eq!(server.stats().dropped, 0);

    stop.store(true, Ordering::Relaxed);
    tokio::time::timeout(DEADLINE, task).await.unwrap().unwrap();
    tokio::time::timeout(DEADLINE, server.shutdown())
        .await
        .unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_never_reads_does_not_slow_publish() {
    let options = Options {
        queue: 256,
        ..Options::default()
    };
    let server = Server::bind_with("127.0.0.1:0", options).unwrap();
    let channel = server.advertise_schema("/positions", &schemas::scene_update());
    let mut stalled = connect(&server.url()).await;
    handshake(&mut stalled).await;
    subscribe(&mut stalled, 1, channel as u64).await;
    until(|| server.stats().subscriptions == 1).await;
    // From here on `stalled` is never read.

    let payload = vec![b'x'; 1024];
    let n = 100_000u64;
    let start = Instant::now();
    for i in 0..n {
        server.publish(channel, i, &payload);
    }
    let took = start.elapsed();
    let stats = server.stats();
    assert!(
        took < Duration::from_secs(2),
        "100k publishes took {took:?}"
    );
    assert_eq!(stats.published, n);
    assert_eq!(stats.queued + stats.dropped, n, "{stats:?}");
    assert!(
        stats.dropped > 0,
        "a stalled client must drop frames: {stats:?}"
    );

    // The stalled client does not hold up the shutdown either.
    tokio::time::timeout(DEADLINE, server.shutdown())
        .await
        .unwrap();
    assert_eq!(server.stats().clients, 0);
    drop(stalled);
}

#[tokio::test]
async fn a_port_in_use_is_named() {
    let first = Server::bind("127.0.0.1:0").unwrap();
    let addr = first.local_addr().to_string();
    let err = Server::bind(&addr).err().expect("the second bind fails");
    assert!(matches!(err, Error::Bind { .. }), "{err:?}");
    let text = err.to_string();
    assert!(text.contains(&addr), "{text}");
    assert!(text.to_lowercase().contains("in use"), "{text}");

    let err = Server::bind("no-port-here").err().unwrap();
    assert!(matches!(err, Error::Address { .. }), "{err:?}");
    assert!(err.to_string().contains("\"no-port-here\""), "{err}");
    first.shutdown().await;
}

#[test]
fn bind_outside_a_runtime_says_so() {
    let err = Server::bind("127.0.0.1:0").err().unwrap();
    assert!(matches!(err, Error::NoRuntime), "{err:?}");
}

#[tokio::test]
async fn a_client_without_the_subprotocol_is_refused() {
    let server = Server::bind("127.0.0.1:0").unwrap();
    let attempt = tokio::time::timeout(DEADLINE, tokio_tungstenite::connect_async(server.url()));
    match attempt.await.unwrap() {
        Err(tokio_tungstenite::tungstenite::Error::Http(response)) => {
            assert_eq!(response.status(), 400);
            let body = String::from_utf8(response.body().clone().unwrap_or_default()).unwrap();
            assert!(body.contains("foxglove.websocket.v1"), "{body}");
        }
        other => panic!("expected an HTTP refusal, got {other:?}"),
    }
    server.shutdown().await;
}
