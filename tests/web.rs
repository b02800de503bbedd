//! The live view in a real browser: a real-time Case 1 swarm with `--web`, its page
//! driven by headless Chromium over WebDriver (`webdriver/`): positions change while
//! it runs, and at the end every agent's `data-events` equals `report.json`. Also
//! `replay` of a finished run over plain HTTP and server-sent events, and
//! `monitor --web` attached to a running swarm.

#[path = "runtime_support/mod.rs"]
mod support;
#[path = "webdriver/mod.rs"]
mod webdriver;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde_json::Value;
use support::*;
use webdriver::Browser;

/// What the page shows: #status's phase and frame count, and per agent
/// (id, events, x, y) from its row's data attributes.
const READ_PAGE: &str = "const s = document.getElementById('status'); \
    return { phase: s.dataset.phase, frames: Number(s.dataset.frames), \
    frame_ms: s.dataset.frameMs, draw_ms: s.dataset.drawMs, \
    agents: Array.from(document.querySelectorAll('[data-agent]')).map(e => \
    [Number(e.dataset.agent), Number(e.dataset.events), e.dataset.x || '', e.dataset.y || '']) };";

fn positions(page: &Value) -> Vec<(String, String)> {
    page["agents"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|r| (r[2].to_string(), r[3].to_string()))
                .collect()
        })
        .unwrap_or_default()
}

/// Polls `run.json` under `out` for the live view's URL.
fn web_url(coord: &mut Coordinator, limit: Duration) -> String {
    let deadline = Instant::now() + limit;
    loop {
        let info = coord.wait_state("starting", limit);
        if let Some(url) = info["web"].as_str() {
            return url.to_owned();
        }
        assert!(Instant::now() < deadline, "no `web` in run.json: {info}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn the_page_in_chromium_moves_and_ends_on_the_report_counts() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("run");
    let cfg = config("case1-state.toml").to_string_lossy().into_owned();
    // The browser first: on a machine without it, installing it takes longer than
    // the run and its linger.
    let browser = Browser::start();
    // 10 s of Case 1 at 2× wall time: about 5 s of running.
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
            "--web",
            "--web-linger",
            "60",
        ],
        &out,
    );
    let url = web_url(&mut coord, Duration::from_secs(30));
    assert!(url.starts_with("http://127.0.0.1:"), "{url}");
    browser.goto(&url);

    // While it runs, positions change from one read to the next, frames arrive.
    let deadline = Instant::now() + Duration::from_secs(30);
    let (mut moved, mut first_running): (bool, Option<(Instant, Value)>) = (false, None);
    let mut shot = false;
    while !(moved && shot) {
        assert!(
            Instant::now() < deadline,
            "positions never changed while running"
        );
        let page = browser.script(READ_PAGE);
        match (&first_running, page["phase"].as_str()) {
            (None, Some("running")) => first_running = Some((Instant::now(), page)),
            (Some((t, first)), Some("running")) => {
                if positions(first) != positions(&page) {
                    moved = true;
                }
                if moved && !shot && t.elapsed() > Duration::from_millis(1500) {
                    // Mid-run: trails and flashing edges on the screenshot.
                    browser.screenshot(&out.join("nominal").join("web.png"));
                    shot = true;
                    let frames = page["frames"].as_f64().unwrap_or(0.0)
                        - first["frames"].as_f64().unwrap_or(0.0);
                    eprintln!(
                        "frames seen by the page: {:.1}/s",
                        frames / t.elapsed().as_secs_f64()
                    );
                }
            }
            (_, Some("finished")) => panic!("the run ended before positions were seen to move"),
            _ => {}
        }
        std::thread::sleep(Duration::from_millis(150));
    }

    // The run ends (report.json written) and the coordinator lingers with the page.
    let report_path = out.join("nominal").join("report.json");
    let deadline = Instant::now() + Duration::from_secs(60);
    while !report_path.exists() {
        assert!(Instant::now() < deadline, "no report.json within 60 s");
        std::thread::sleep(Duration::from_millis(50));
    }
    let report = report(&out, "nominal");
    let want: Vec<(u64, u64)> = report
        .agents
        .iter()
        .map(|a| (a.id as u64, a.events))
        .collect();
    let deadline = Instant::now() + Duration::from_secs(15);
    let page = loop {
        let page = browser.script(READ_PAGE);
        let seen: Vec<(u64, u64)> = page["agents"]
            .as_array()
            .expect("agent rows")
            .iter()
            .map(|r| {
                (
                    r[0].as_u64().unwrap_or(0),
                    r[1].as_u64().unwrap_or(u64::MAX),
                )
            })
            .collect();
        if seen == want && page["phase"] == "finished" {
            break page;
        }
        assert!(
            Instant::now() < deadline,
            "the page's counts {seen:?} (phase {}) never equalled report.json's {want:?}",
            page["phase"]
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    for a in &report.agents {
        let wire = a.wire.as_ref().expect("run reports carry wire figures");
        assert_eq!(wire.events_counted, a.events, "agent {}", a.id);
    }
    browser.screenshot(&out.join("nominal").join("web-final.png"));
    assert!(page["frames"].as_u64().unwrap_or(0) > 10, "{page}");
    drop(browser);

    // Ctrl-C ends the linger at once, and the run still succeeded.
    send_signal(coord.pid(), libc::SIGINT);
    let finished = coord.wait(Duration::from_secs(10));
    assert!(finished.status.success(), "{}", finished.stderr);
    assert!(
        finished.stderr.contains("live view at http://127.0.0.1:"),
        "{}",
        finished.stderr
    );
    if let Ok(keep) = std::env::var("WEB_SCREENSHOT_TO") {
        let _ = std::fs::copy(out.join("nominal").join("web.png"), keep);
    }
}

/// A started `replay` or `monitor`, killed on drop.
struct Replay(Child);

impl Drop for Replay {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `coordinator replay DIR --config CFG <extra>`, and the URL it prints.
fn start_replay(dir: &Path, cfg: &Path, extra: &[&str]) -> (Replay, String) {
    let child = Command::new(bin())
        .arg("replay")
        .arg(dir)
        .arg("--config")
        .arg(cfg)
        .args(extra)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("starting replay");
    let mut replay = Replay(child);
    let rx = lines_of(&mut replay.0);
    let line = rx
        .recv_timeout(Duration::from_secs(20))
        .expect("replay printed no URL");
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://"))
        .unwrap_or_else(|| panic!("no URL in {line:?}"))
        .to_owned();
    (replay, url)
}

/// An HTTP/1.0 GET (close-delimited, no chunking): status line and body.
fn get(addr: &str, path: &str) -> (String, String) {
    let mut s = TcpStream::connect(addr).expect("connecting to the page");
    s.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("timeout");
    write!(s, "GET {path} HTTP/1.0\r\nHost: {addr}\r\n\r\n").expect("request");
    let mut text = String::new();
    s.read_to_string(&mut text).expect("an answer");
    let (head, body) = text.split_once("\r\n\r\n").expect("headers and body");
    (
        head.lines().next().unwrap_or("").to_owned(),
        body.to_owned(),
    )
}

#[test]
fn replay_plays_the_trace_to_the_report() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("sim");
    let cfg = config("case1-state.toml");
    simulate(&cfg, "nominal", &out);
    let dir = out.join("nominal");

    // Without run.json beside it, it needs --config, and says so.
    let no_config = Command::new(bin())
        .arg("replay")
        .arg(&dir)
        .output()
        .expect("running replay");
    assert_eq!(no_config.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&no_config.stderr);
    assert!(stderr.contains("--config"), "{stderr}");

    let (_replay, url) = start_replay(&dir, &cfg, &["--speed", "10", "--linger", "30"]);
    let addr = url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .to_owned();

    let (status, page) = get(&addr, "/");
    assert!(status.contains("200"), "{status}");
    assert!(
        page.contains("<canvas") && page.contains("/app.js"),
        "{page}"
    );
    let (_, app) = get(&addr, "/app.js");
    assert!(app.contains("EventSource"), "the embedded script");

    // The event stream: the layout first, then frames up to the final one.
    let mut s = TcpStream::connect(&addr).expect("connecting to /events");
    s.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("timeout");
    write!(s, "GET /events HTTP/1.0\r\nHost: {addr}\r\n\r\n").expect("request");
    let report = report(&out, "nominal");
    let (mut kind, mut layout, mut frames) = (String::new(), None::<Value>, 0u32);
    let deadline = Instant::now() + Duration::from_secs(30);
    let last = 'read: {
        for line in BufReader::new(s).lines() {
            assert!(Instant::now() < deadline, "no final frame within 30 s");
            let line = line.expect("reading the event stream");
            if let Some(k) = line.strip_prefix("event: ") {
                kind = k.to_owned();
            } else if let Some(data) = line.strip_prefix("data: ") {
                let v: Value = serde_json::from_str(data).expect("JSON data");
                if kind == "layout" {
                    layout = Some(v);
                } else {
                    assert!(layout.is_some(), "a frame before the layout");
                    frames += 1;
                    if v["phase"] == "finished" {
                        break 'read v;
                    }
                }
            }
        }
        panic!("the event stream ended before the final frame");
    };
    let layout = layout.expect("a layout");
    assert_eq!(layout["n"], 10);
    assert_eq!(layout["paper"][0], 26);
    assert!(frames >= 3, "{frames} frames");
    let events: Vec<u64> = report.agents.iter().map(|a| a.events).collect();
    assert_eq!(last["events"], serde_json::json!(events));
    assert_eq!(last["instant"], report.steps as u64);
    assert_eq!(
        last["final_errors"]["follower"].as_f64(),
        Some(report.final_follower_error)
    );
    assert!(Path::new(&dir.join("trace.csv")).exists());
}

/// Not in the suite (about a minute): 1000 generated agents replayed in Chromium at
/// real speed. Prints the frames per second the page gets, the longest it took to
/// file and to draw a frame, and how fast it answered WebDriver's scripts. `cargo test --release --workspace --test
/// web -- --ignored --nocapture`.
#[test]
#[ignore]
fn a_thousand_agents_replayed_in_chromium() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = tmp.path().join("gen-1000.toml");
    let out = Command::new(bin())
        .args(["generate", "--agents", "1000", "--seed", "7", "-o"])
        .arg(&cfg)
        .output()
        .expect("generate");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let sim = tmp.path().join("sim");
    simulate_with(&cfg, "nominal", &sim, &["--trace-every", "5"]);
    let (_replay, url) = start_replay(&sim.join("nominal"), &cfg, &["--linger", "30"]);
    let browser = Browser::start();
    browser.goto(&url);
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut first: Option<(Instant, f64)> = None;
    let mut answers = Vec::new();
    loop {
        let t = Instant::now();
        let page = browser.script(READ_PAGE);
        answers.push(t.elapsed().as_secs_f64() * 1e3);
        let frames = page["frames"].as_f64().unwrap_or(0.0);
        if page["phase"] == "running" && first.is_none() {
            first = Some((Instant::now(), frames));
        }
        if page["phase"] == "finished" {
            let (t0, f0) = first.expect("the page saw the replay running");
            let first_answer = answers[0];
            answers.sort_by(f64::total_cmp);
            eprintln!(
                "1000 agents: the page got {:.1} frames/s while running; longest to file a \
                 frame {} ms, to draw one {} ms; WebDriver script answers (ms): first \
                 {first_answer:.0}, median {:.0}, slowest {:.0} of {}",
                (frames - f0) / t0.elapsed().as_secs_f64(),
                page["frame_ms"],
                page["draw_ms"],
                answers[answers.len() / 2],
                answers[answers.len() - 1],
                answers.len()
            );
            browser.screenshot(&sim.join("nominal").join("web-1000.png"));
            if let Ok(keep) = std::env::var("WEB_SCREENSHOT_1000_TO") {
                let _ = std::fs::copy(sim.join("nominal").join("web-1000.png"), keep);
            }
            break;
        }
        assert!(
            Instant::now() < deadline,
            "the replay did not finish within 60 s"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// The text a child prints on stdout, line by line, through a channel.
fn lines_of(child: &mut Child) -> mpsc::Receiver<String> {
    let stdout = child.stdout.take().expect("stdout");
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    rx
}

#[test]
fn monitor_web_attaches_to_a_running_swarm() {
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
    let child = Command::new(bin())
        .args(["monitor", "--web", "--web-linger", "20", "--out"])
        .arg(&out)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("starting monitor --web");
    let mut monitor = Replay(child);
    let rx = lines_of(&mut monitor.0);
    let line = rx
        .recv_timeout(Duration::from_secs(20))
        .expect("monitor --web printed no URL");
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://"))
        .unwrap_or_else(|| panic!("no URL in {line:?}"));
    let addr = url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .to_owned();
    let finished = coord.wait(Duration::from_secs(60));
    assert!(finished.status.success(), "{}", finished.stderr);
    let report = report(&out, "nominal");
    let want: Vec<u64> = report.agents.iter().map(|a| a.events).collect();
    let deadline = Instant::now() + Duration::from_secs(15);
    loop {
        let (_, body) = get(&addr, "/state.json");
        let v: Value = serde_json::from_str(&body).expect("state.json");
        if v["frame"]["phase"] == "finished" && v["frame"]["events"] == serde_json::json!(want) {
            assert_eq!(v["layout"]["scenario"], "nominal");
            assert_eq!(v["frame"]["report_events"], serde_json::json!(want));
            break;
        }
        assert!(
            Instant::now() < deadline,
            "monitor --web never showed the report's counts {want:?}: {}",
            v["frame"]
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}
