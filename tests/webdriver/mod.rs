//! A small WebDriver client for the browser tests: starts `chromedriver` on a port it
//! chooses itself (`--port=0`, read back from its first line), opens one headless
//! Chromium session, navigates, runs scripts, takes screenshots. Plain HTTP/1.1 over
//! std's TcpStream with JSON bodies; every read has a timeout and every wait a
//! deadline. Dropping the [`Browser`] ends the session and kills chromedriver's whole
//! process group (Chromium included) on every exit path, a failed test's too.

#![allow(dead_code)]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde_json::{json, Value};

pub const CHROMIUM: &str = "/usr/bin/chromium";

/// chromedriver and one Chromium session.
pub struct Browser {
    child: Child,
    port: u16,
    session: Option<String>,
    _profile: tempfile::TempDir,
}

impl Drop for Browser {
    fn drop(&mut self) {
        if let Some(id) = self.session.take() {
            let _ = self.request(
                "DELETE",
                &format!("/session/{id}"),
                None,
                Duration::from_secs(5),
            );
        }
        // chromedriver leads its own process group; Chromium's processes are in it.
        // SAFETY: kill(2) on the group this test created; no memory involved.
        unsafe {
            libc::kill(-(self.child.id() as i32), libc::SIGKILL);
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn chromedriver() -> String {
    ["/usr/bin/chromedriver", "/usr/lib/chromium/chromedriver"]
        .iter()
        .find(|p| Path::new(p).exists())
        .map(|p| p.to_string())
        .unwrap_or_else(|| "chromedriver".to_owned())
}

/// Installs Debian's Chromium and ChromeDriver if they are missing (what `.ci/run`
/// does first), once per test binary, so that the README's test command alone does
/// everything on a fresh machine.
fn ensure_installed() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let have = |p: &str| Path::new(p).exists();
        if have(CHROMIUM)
            && (have("/usr/bin/chromedriver") || have("/usr/lib/chromium/chromedriver"))
        {
            return;
        }
        eprintln!("installing chromium and chromium-driver with apt-get");
        let ok = Command::new("sh")
            .args([
                "-c",
                "apt-get update -q && DEBIAN_FRONTEND=noninteractive \
                 apt-get install -y -q chromium chromium-driver",
            ])
            .status()
            .is_ok_and(|s| s.success());
        assert!(
            ok,
            "installing chromium and chromium-driver failed (.ci/run does it as root)"
        );
    });
}

impl Browser {
    /// Starts chromedriver and a headless Chromium with a fresh profile.
    pub fn start() -> Browser {
        ensure_installed();
        assert!(
            Path::new(CHROMIUM).exists(),
            "{CHROMIUM} is missing: `apt-get install -y chromium chromium-driver` (.ci/run does)"
        );
        let mut child = Command::new(chromedriver())
            .arg("--port=0")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .process_group(0)
            .spawn()
            .expect("starting chromedriver (apt-get install -y chromium-driver)");
        let stdout = child.stdout.take().expect("chromedriver's stdout");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let profile = tempfile::tempdir().expect("a profile dir");
        let mut browser = Browser {
            child,
            port: 0,
            session: None,
            _profile: profile,
        };
        let deadline = Instant::now() + Duration::from_secs(20);
        while browser.port == 0 {
            let left = deadline.saturating_duration_since(Instant::now());
            let line = rx
                .recv_timeout(left)
                .expect("chromedriver did not say its port within 20 s");
            if let Some(rest) = line.split("started successfully on port ").nth(1) {
                browser.port = rest
                    .trim_end_matches('.')
                    .trim()
                    .parse()
                    .expect("chromedriver's port");
            }
        }
        let profile = browser._profile.path().display().to_string();
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {
                "binary": CHROMIUM,
                "args": [
                    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                    "--no-first-run", "--disable-background-networking",
                    "--disable-component-update", "--disable-sync",
                    "--window-size=1300,1100",
                    format!("--user-data-dir={profile}"),
                ]
            }
        }}});
        let v = browser.request("POST", "/session", Some(&caps), Duration::from_secs(60));
        let id = v["value"]["sessionId"]
            .as_str()
            .unwrap_or_else(|| panic!("no WebDriver session: {v}"))
            .to_owned();
        browser.session = Some(id);
        browser
    }

    fn session(&self) -> &str {
        self.session.as_deref().expect("a session")
    }

    /// One WebDriver command; its JSON answer.
    fn request(&self, method: &str, path: &str, body: Option<&Value>, limit: Duration) -> Value {
        let mut s =
            TcpStream::connect(("127.0.0.1", self.port)).expect("connecting to chromedriver");
        s.set_read_timeout(Some(limit)).expect("read timeout");
        s.set_write_timeout(Some(limit)).expect("write timeout");
        let body = body.map(Value::to_string).unwrap_or_default();
        // chromedriver does not answer HTTP/1.0: HTTP/1.1, one request per connection.
        let head = format!(
            "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nConnection: close\r\n\
             Content-Type: application/json\r\nContent-Length: {}\r\n\r\n",
            self.port,
            body.len()
        );
        s.write_all(head.as_bytes())
            .expect("sending to chromedriver");
        s.write_all(body.as_bytes())
            .expect("sending to chromedriver");
        // chromedriver may keep the connection open: read the headers, then the
        // body by its Content-Length (or its chunks).
        let mut r = BufReader::new(s);
        let mut head = String::new();
        loop {
            let mut line = String::new();
            let got = r
                .read_line(&mut line)
                .unwrap_or_else(|e| panic!("{method} {path}: no answer within {limit:?}: {e}"));
            if got == 0 || line == "\r\n" {
                break;
            }
            head.push_str(&line.to_ascii_lowercase());
        }
        let length = head
            .lines()
            .find_map(|l| l.strip_prefix("content-length:"))
            .and_then(|n| n.trim().parse::<usize>().ok());
        let body = match length {
            Some(n) => {
                let mut buf = vec![0; n];
                r.read_exact(&mut buf)
                    .unwrap_or_else(|e| panic!("{method} {path}: short answer: {e}"));
                String::from_utf8_lossy(&buf).into_owned()
            }
            None => {
                let mut rest = String::new();
                let _ = r.read_to_string(&mut rest);
                if head.contains("transfer-encoding: chunked") {
                    dechunk(&rest)
                } else {
                    rest
                }
            }
        };
        serde_json::from_str(&body).unwrap_or_else(|e| panic!("{method} {path}: {e}: {head}{body}"))
    }

    fn command(&self, method: &str, what: &str, body: Option<&Value>) -> Value {
        let path = format!("/session/{}/{what}", self.session());
        let v = self.request(method, &path, body, Duration::from_secs(30));
        if v["value"]["error"].is_string() {
            panic!("WebDriver {what}: {}", v["value"]);
        }
        v["value"].clone()
    }

    pub fn goto(&self, url: &str) {
        self.command("POST", "url", Some(&json!({ "url": url })));
    }

    /// Runs `script` (a function body; `return` gives the value) in the page.
    pub fn script(&self, script: &str) -> Value {
        self.command(
            "POST",
            "execute/sync",
            Some(&json!({ "script": script, "args": [] })),
        )
    }

    /// Saves a PNG of the window.
    pub fn screenshot(&self, path: &Path) {
        let v = self.command("GET", "screenshot", None);
        let png = base64(v.as_str().expect("a base64 screenshot"));
        assert!(png.starts_with(b"\x89PNG"), "not a PNG");
        std::fs::write(path, png).expect("writing the screenshot");
    }
}

/// The body of a chunked HTTP/1.1 answer.
fn dechunk(mut body: &str) -> String {
    let mut out = String::new();
    while let Some((size, rest)) = body.split_once("\r\n") {
        let Ok(n) = usize::from_str_radix(size.trim(), 16) else {
            break;
        };
        if n == 0 || rest.len() < n {
            break;
        }
        out.push_str(&rest[..n]);
        body = rest[n..].trim_start_matches("\r\n");
    }
    out
}

/// Standard base64 (the screenshot) without a dependency.
fn base64(text: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => Some(c - b'A'),
        b'a'..=b'z' => Some(c - b'a' + 26),
        b'0'..=b'9' => Some(c - b'0' + 52),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    };
    let mut out = Vec::with_capacity(text.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0);
    for v in text.bytes().filter_map(val) {
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    out
}

#[test]
fn base64_and_chunks_decode() {
    assert_eq!(dechunk("3\r\nabc\r\n2\r\nde\r\n0\r\n\r\n"), "abcde");
    assert_eq!(base64("aGVsbG8="), b"hello");
    assert_eq!(base64("iVBORw=="), b"\x89PNG");
}
