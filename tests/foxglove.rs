//! `--foxglove`: a real-time Case 1 swarm served to clients of the Foxglove WebSocket
//! protocol (`foxglove.websocket.v1`, tokio-tungstenite here). One client subscribes
//! to the positions and the events and receives frames while the run goes on; one
//! sends garbage and is answered with a status; one subscribes and never reads. The
//! run completes with exact counts, the events channel ends on report.json's counts,
//! and it keeps time like the same run without `--foxglove` (run just before). Also:
//! an address in use fails before any agent exists, and `monitor --foxglove --web`
//! attaches to a running swarm and ends with it.

#[path = "runtime_support/mod.rs"]
mod support;

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use serde_json::{json, Value};
use support::*;
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::HeaderValue;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

type Ws = WebSocketStream<MaybeTlsStream<TcpStream>>;

/// The longest any single read of a client may wait.
const WAIT: Duration = Duration::from_secs(20);

/// Polls `run.json` under the coordinator's `out` for the Foxglove URL.
fn foxglove_url(coord: &mut Coordinator, limit: Duration) -> String {
    let deadline = Instant::now() + limit;
    loop {
        let info = coord.wait_state("starting", limit);
        if let Some(url) = info["foxglove"].as_str() {
            return url.to_owned();
        }
        assert!(
            Instant::now() < deadline,
            "no `foxglove` in run.json: {info}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

async fn connect(url: &str) -> Ws {
    let mut request = url.into_client_request().expect("a ws:// URL");
    request.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        HeaderValue::from_static("foxglove.websocket.v1"),
    );
    let (ws, response) = tokio::time::timeout(WAIT, tokio_tungstenite::connect_async(request))
        .await
        .expect("connecting timed out")
        .expect("connecting failed");
    assert_eq!(
        response.headers().get("sec-websocket-protocol").unwrap(),
        "foxglove.websocket.v1"
    );
    ws
}

/// The next text or binary message; `None` once the server closed the connection.
async fn next(ws: &mut Ws) -> Option<Message> {
    loop {
        let m = tokio::time::timeout(WAIT, ws.next())
            .await
            .expect("no message from the server within the deadline");
        match m {
            None | Some(Err(_)) | Some(Ok(Message::Close(_))) => return None,
            Some(Ok(m @ (Message::Text(_) | Message::Binary(_)))) => return Some(m),
            Some(Ok(_)) => {}
        }
    }
}

/// Reads up to the `advertise`: channel id by topic, and their schema names.
async fn channels(ws: &mut Ws) -> BTreeMap<String, (u64, String)> {
    loop {
        let Some(Message::Text(t)) = next(ws).await else {
            panic!("the connection ended before an advertise");
        };
        let v: Value = serde_json::from_str(t.as_str()).expect("JSON text");
        if v["op"] == "advertise" {
            return v["channels"]
                .as_array()
                .expect("channels")
                .iter()
                .map(|c| {
                    let topic = c["topic"].as_str().unwrap().to_owned();
                    let schema = c["schemaName"].as_str().unwrap().to_owned();
                    (topic, (c["id"].as_u64().unwrap(), schema))
                })
                .collect();
        }
    }
}

async fn subscribe(ws: &mut Ws, subs: &[(u32, u64)]) {
    let subs: Vec<Value> = subs
        .iter()
        .map(|(id, ch)| json!({ "id": id, "channelId": ch }))
        .collect();
    let m = json!({ "op": "subscribe", "subscriptions": subs }).to_string();
    ws.send(Message::text(m)).await.expect("subscribing");
}

/// A `messageData` frame: subscription id and JSON payload.
fn message_data(bytes: &[u8]) -> (u32, Value) {
    assert!(bytes.len() > 13 && bytes[0] == 1, "not a messageData frame");
    let sub = u32::from_le_bytes(bytes[1..5].try_into().unwrap());
    let payload = serde_json::from_slice(&bytes[13..]).expect("a JSON payload");
    (sub, payload)
}

/// What the subscribing client saw.
#[derive(Default)]
struct Seen {
    /// Positions frames received before report.json existed.
    positions_while_running: usize,
    positions: usize,
    /// Distinct agent-1 positions seen (it moves).
    agent1: Vec<String>,
    agents_seen: usize,
    /// The highest running count per agent on the events channel.
    events: BTreeMap<u64, u64>,
    event_messages: u64,
}

/// Reads the subscriber until the server closes the connection (the run's end).
async fn watch(mut ws: Ws, report: std::path::PathBuf) -> Seen {
    let mut seen = Seen::default();
    while let Some(m) = next(&mut ws).await {
        let Message::Binary(b) = m else { continue };
        match message_data(&b) {
            (1, v) => {
                seen.positions += 1;
                if !report.exists() {
                    seen.positions_while_running += 1;
                }
                let entities = v["entities"].as_array().expect("a SceneUpdate");
                seen.agents_seen = seen.agents_seen.max(entities.len());
                if let Some(a1) = entities.iter().find(|e| e["id"] == "agent-1") {
                    assert_eq!(a1["frame_id"], "formation");
                    let p = a1["spheres"][0]["pose"]["position"].to_string();
                    if seen.agent1.last() != Some(&p) {
                        seen.agent1.push(p);
                    }
                }
            }
            (2, v) => {
                seen.event_messages += 1;
                let (agent, events) = (v["agent"].as_u64().unwrap(), v["events"].as_u64().unwrap());
                let best = seen.events.entry(agent).or_default();
                *best = (*best).max(events);
            }
            (sub, _) => panic!("a frame for subscription {sub}, never asked for"),
        }
    }
    seen
}

/// A run's `run_s` (runtime.json) and its agents' late ticks in all.
fn timing(out: &std::path::Path) -> (f64, u64) {
    let dir = out.join("nominal");
    let t: Value = serde_json::from_str(&read(&dir.join("runtime.json"))).expect("runtime.json");
    let late = report(out, "nominal")
        .agents
        .iter()
        .map(|a| {
            a.wire
                .as_ref()
                .and_then(|w| w.tick_overruns)
                .expect("late ticks")
        })
        .sum();
    (t["run_s"].as_f64().expect("run_s"), late)
}

#[test]
fn foxglove_clients_watch_a_real_time_run_that_keeps_its_counts_and_clock() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let (base, out) = (tmp.path().join("base"), tmp.path().join("run"));
    let cfg = config("case1-state.toml").to_string_lossy().into_owned();
    // 10 s of Case 1 at 4× wall time: 2.5 s of running; first without --foxglove.
    let speedup = 4.0;
    let args = [
        "run",
        &cfg,
        "--scenario",
        "nominal",
        "--mode",
        "realtime",
        "--speedup",
        "4",
    ];
    run_ok(&args, &base, Duration::from_secs(60));
    let mut coord = Coordinator::start(&[&args[..], &["--foxglove"]].concat(), &out);
    let url = foxglove_url(&mut coord, Duration::from_secs(30));
    assert!(url.starts_with("ws://127.0.0.1:"), "{url}");
    let report_path = out.join("nominal").join("report.json");

    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("a runtime");
    let (seen, stalled) = rt.block_on(async {
        // The subscriber: positions and events.
        let mut ws = connect(&url).await;
        let ch = channels(&mut ws).await;
        let topics: Vec<&str> = ch.keys().map(String::as_str).collect();
        assert_eq!(
            topics,
            [
                "/swarm/edges",
                "/swarm/events",
                "/swarm/positions",
                "/swarm/targets"
            ]
        );
        assert_eq!(ch["/swarm/positions"].1, "foxglove.SceneUpdate");
        assert_eq!(ch["/swarm/events"].1, "affine_swarm.Event");
        let (positions, events) = (ch["/swarm/positions"].0, ch["/swarm/events"].0);
        subscribe(&mut ws, &[(1, positions), (2, events)]).await;
        let watcher = tokio::spawn(watch(ws, report_path.clone()));

        // A client that subscribes to everything and never reads.
        let mut stalled = connect(&url).await;
        let every: Vec<(u32, u64)> = ch.values().zip(10..).map(|(c, i)| (i, c.0)).collect();
        subscribe(&mut stalled, &every).await;

        // A client sending garbage: answered with an error status, the run goes on.
        let mut bad = connect(&url).await;
        bad.send(Message::text("{not json")).await.expect("sending");
        bad.send(Message::binary(vec![0xff; 64]))
            .await
            .expect("sending");
        bad.send(Message::text(
            r#"{"op":"subscribe","subscriptions":[{"id":1,"channelId":999}]}"#,
        ))
        .await
        .expect("sending");
        let mut statuses = Vec::new();
        while statuses.len() < 2 {
            match next(&mut bad).await {
                Some(Message::Text(t)) => {
                    let v: Value = serde_json::from_str(t.as_str()).expect("JSON");
                    if v["op"] == "status" {
                        statuses.push(v);
                    }
                }
                Some(_) => {}
                None => break,
            }
        }
        assert!(
            statuses.iter().any(
                |s| s["level"] == 2 && s["message"].as_str().unwrap_or("").contains("not JSON")
            ),
            "{statuses:?}"
        );
        drop(bad);

        let seen = tokio::time::timeout(Duration::from_secs(90), watcher)
            .await
            .expect("the subscriber's connection did not end within 90 s")
            .expect("the subscriber's task");
        (seen, stalled)
    });
    drop(stalled);

    let finished = coord.wait(Duration::from_secs(30));
    assert!(finished.status.success(), "{}", finished.stderr);
    assert!(
        finished.stderr.contains(&format!("foxglove at {url}")),
        "{}",
        finished.stderr
    );

    // Frames while running, and the agents moving in them.
    assert!(
        seen.positions_while_running >= 5,
        "{} positions frames while running ({} in all)",
        seen.positions_while_running,
        seen.positions
    );
    assert!(seen.agent1.len() >= 3, "agent 1 at {:?}", seen.agent1);

    // The counts: exact on the wire, and the events channel ends on them.
    let report = report(&out, "nominal");
    assert_eq!(seen.agents_seen, report.agents.len());
    let mut total = 0;
    for a in &report.agents {
        let w = a.wire.as_ref().expect("a run report has wire figures");
        assert_eq!(w.events_counted, w.events_reported, "agent {}", a.id);
        assert_eq!(w.events_reported, a.events, "agent {}", a.id);
        assert_eq!(
            seen.events.get(&(a.id as u64)).copied().unwrap_or(0),
            a.events,
            "agent {}: the events channel's last count",
            a.id
        );
        total += a.events;
    }
    assert_eq!(seen.event_messages, total, "one message per event");
    assert_eq!(report.total_events(), total);

    // The timing: the run took its real time (duration / speed-up), as long as the
    // run without --foxglove, and its agents' ticks were not later than there (the
    // machine is shared: a few ticks are late anyway; the margin is generous).
    let (run_s, late) = timing(&out);
    let (base_s, base_late) = timing(&base);
    let want = report.duration_s / speedup;
    eprintln!(
        "run {run_s:.3} s with --foxglove, {base_s:.3} s without (due {want:.3} s); \
         late ticks {late} with, {base_late} without"
    );
    assert!(
        (run_s - want).abs() < 0.5 && (run_s - base_s).abs() < 0.3,
        "the run took {run_s:.3} s, not {want:.3} s (without --foxglove: {base_s:.3} s)"
    );
    let ticks = (report.steps * report.agents.len()) as u64;
    assert!(
        late <= 2 * base_late + ticks / 20,
        "{late} of {ticks} ticks late with --foxglove, {base_late} without"
    );
    let info: Value = serde_json::from_str(&read(&out.join("run.json"))).expect("run.json");
    assert_eq!(info["foxglove"], url.as_str());
}

#[test]
fn an_address_in_use_fails_before_any_agent_is_spawned() {
    let _serial = serial();
    let taken = std::net::TcpListener::bind("127.0.0.1:0").expect("binding a port");
    let addr = taken.local_addr().expect("its address").to_string();
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("run");
    let cfg = config("case1-state.toml").to_string_lossy().into_owned();
    let flag = format!("--foxglove={addr}");
    let mut coord = Coordinator::start(
        &[
            "run",
            &cfg,
            "--scenario",
            "nominal",
            "--mode",
            "realtime",
            &flag,
        ],
        &out,
    );
    let finished = coord.wait(Duration::from_secs(30));
    assert!(!finished.status.success());
    assert!(
        finished.stderr.contains(&addr) && finished.stderr.contains("--foxglove"),
        "the error names the flag and the address: {}",
        finished.stderr
    );
    // Nothing was spawned: run.json (if any) never got past "starting", and no agent
    // log exists.
    if let Ok(text) = std::fs::read_to_string(out.join("run.json")) {
        let v: Value = serde_json::from_str(&text).expect("run.json");
        assert_eq!(v["state"], "starting", "{v}");
        assert!(agent_pids(&v).is_empty(), "{v}");
    }
    let logs = std::fs::read_dir(out.join("nominal"))
        .map(|d| d.filter_map(Result::ok).count())
        .unwrap_or(0);
    assert_eq!(logs, 0, "files under {}/nominal", out.display());
    drop(taken);

    // A malformed address is refused by name too.
    let mut coord = Coordinator::start(
        &["run", &cfg, "--scenario", "nominal", "--foxglove=nowhere"],
        &out,
    );
    let finished = coord.wait(Duration::from_secs(30));
    assert!(!finished.status.success());
    assert!(finished.stderr.contains("nowhere"), "{}", finished.stderr);
}

/// A child killed on drop (the `monitor` of a test).
struct Child(std::process::Child);

impl Drop for Child {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn monitor_foxglove_and_web_attach_to_a_running_swarm() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};

    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("run");
    let cfg = config("case1-state.toml").to_string_lossy().into_owned();
    let mut coord = Coordinator::start(
        &[
            "run",
            &cfg,
            "--scenario",
            "nominal",
            "--mode",
            "realtime",
            "--speedup",
            "2",
        ],
        &out,
    );
    coord.wait_state("spawned", Duration::from_secs(30));
    let mut monitor = Child(
        Command::new(bin())
            .args([
                "monitor",
                "--foxglove",
                "--web",
                "--web-linger",
                "0",
                "--out",
            ])
            .arg(&out)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("starting monitor --foxglove --web"),
    );
    let stdout = monitor.0.stdout.take().expect("stdout");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let (mut ws_url, mut web) = (None, false);
    while ws_url.is_none() || !web {
        let line = rx
            .recv_timeout(Duration::from_secs(20))
            .expect("monitor printed no foxglove and live view URLs");
        if let Some(u) = line.strip_prefix("monitor: foxglove at ") {
            ws_url = Some(u.trim().to_owned());
        }
        web |= line.starts_with("monitor: live view at http://");
    }
    let url = ws_url.unwrap_or_default();
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("a runtime");
    let frames = rt.block_on(async {
        let mut ws = connect(&url).await;
        let ch = channels(&mut ws).await;
        subscribe(&mut ws, &[(1, ch["/swarm/positions"].0)]).await;
        let mut frames = 0;
        while frames < 5 {
            match next(&mut ws).await {
                Some(Message::Binary(b)) => {
                    let (sub, v) = message_data(&b);
                    assert_eq!(sub, 1);
                    assert!(v["entities"].is_array(), "{v}");
                    frames += 1;
                }
                Some(_) => {}
                None => break,
            }
        }
        frames
    });
    assert_eq!(frames, 5, "positions frames from monitor --foxglove");
    let finished = coord.wait(Duration::from_secs(60));
    assert!(finished.status.success(), "{}", finished.stderr);
    // The monitor ends by itself once the run is over.
    let deadline = Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Some(s) = monitor.0.try_wait().expect("polling the monitor") {
            break s;
        }
        assert!(
            Instant::now() < deadline,
            "monitor still running after the run"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "{status}");
}
