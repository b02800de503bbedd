//! The patched TCP link (vendor/zenoh-link-tcp, PATCH.md) reads through a buffer of
//! its own: one `recvfrom` takes whatever has arrived, and the RX task's reads of a
//! batch's length and body are served from it. These tests send payloads of every
//! size around the buffer's edges, alone and in bursts that arrive as one read,
//! through a router on 127.0.0.1 to a client, and check each arrives whole, once, in
//! order. Every wait has a deadline.

use std::time::Duration;

use net::{bound_endpoint, client_config, open, router_config, RouterOptions};
use tokio::sync::mpsc;

const DEADLINE: Duration = Duration::from_secs(30);

/// A payload of `len` bytes that names its index, so a cut or a mix-up shows.
fn payload(i: usize, len: usize) -> Vec<u8> {
    (0..len).map(|j| (i * 31 + j * 7) as u8).collect()
}

/// Publishes every payload of `sizes` (`burst` of them back to back, then a wait for
/// the subscriber to catch up) and checks what the subscriber got.
async fn round_trip(sizes: &[usize], burst: usize) {
    let router = open(router_config(&RouterOptions::default()).unwrap())
        .await
        .unwrap();
    let endpoint = bound_endpoint(&router).await.unwrap();
    let sub_session = open(client_config(&endpoint, 10_000).unwrap())
        .await
        .unwrap();
    let pub_session = open(client_config(&endpoint, 10_000).unwrap())
        .await
        .unwrap();
    let (tx, mut rx) = mpsc::unbounded_channel();
    let _sub = sub_session
        .declare_subscriber("test/rx-buffer")
        .callback(move |s| {
            let _ = tx.send(s.payload().to_bytes().into_owned());
        })
        .await
        .unwrap();
    let publisher = pub_session
        .declare_publisher("test/rx-buffer")
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .await
        .unwrap();
    // The subscriber is known to the publisher once a probe gets through.
    let ready = tokio::time::timeout(DEADLINE, async {
        loop {
            publisher.put(b"probe".to_vec()).await.unwrap();
            if let Ok(Some(_)) = tokio::time::timeout(Duration::from_millis(50), rx.recv()).await {
                return;
            }
        }
    })
    .await;
    assert!(ready.is_ok(), "no probe got through in {DEADLINE:?}");
    // Probes still in flight.
    while let Ok(Some(_)) = tokio::time::timeout(Duration::from_millis(200), rx.recv()).await {}

    for (start, chunk) in sizes.chunks(burst).enumerate() {
        for (k, &len) in chunk.iter().enumerate() {
            publisher
                .put(payload(start * burst + k, len))
                .await
                .unwrap();
        }
        for (k, &len) in chunk.iter().enumerate() {
            let i = start * burst + k;
            let got = tokio::time::timeout(DEADLINE, rx.recv())
                .await
                .unwrap_or_else(|_| panic!("payload {i} ({len} bytes) never arrived"))
                .expect("the subscriber is alive");
            assert_eq!(got.len(), len, "payload {i}: its length");
            assert!(
                got == payload(i, len),
                "payload {i} ({len} bytes) arrived changed"
            );
        }
    }
    // Nothing more than what was sent.
    let extra = tokio::time::timeout(Duration::from_millis(200), rx.recv()).await;
    assert!(extra.is_err(), "an extra payload arrived");
    drop((pub_session, sub_session, router));
}

/// Sizes around the link's 8 KiB buffer, a zenoh batch's limit and fragmentation.
fn edge_sizes() -> Vec<usize> {
    let mut v = vec![0, 1, 2, 3, 16, 100, 1000];
    for edge in [8192usize, 16384, 65535] {
        v.extend([
            edge - 70,
            edge - 3,
            edge - 2,
            edge - 1,
            edge,
            edge + 1,
            edge + 2,
        ]);
    }
    v.extend([100_000, 300_000, 5, 7]);
    v
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_size_arrives_whole_one_at_a_time() {
    round_trip(&edge_sizes(), 1).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bursts_read_at_once_arrive_whole_and_in_order() {
    let mut sizes = edge_sizes();
    // Many small ones back to back: several batches per read of the socket.
    sizes.extend(std::iter::repeat_n(40, 500));
    sizes.extend((0..200).map(|i| (i * 97) % 9000));
    round_trip(&sizes, 50).await;
}
