//! `examples/python/watch.py` as a child of the test: started on an endpoint, its
//! standard output read line by line on a thread, killed on drop; and the lines it
//! prints, parsed with every float exact.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde_json::Value;

use crate::python;
use crate::support::read;

/// A running watch.py, killed on drop.
pub struct Watcher {
    child: Child,
    lines: mpsc::Receiver<String>,
    stderr: PathBuf,
}

impl Drop for Watcher {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

impl Watcher {
    /// `python watch.py ENDPOINT --run RUN --seconds 300 --hex`, stderr to `dir`.
    pub fn start(python: &Path, endpoint: &str, run: &str, dir: &Path) -> Watcher {
        let stderr = dir.join("watch.stderr");
        let mut child = Command::new(python)
            .arg(python::watch_py())
            .args([endpoint, "--run", run, "--seconds", "300", "--hex"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(std::fs::File::create(&stderr).expect("stderr file"))
            .spawn()
            .expect("starting watch.py");
        let out = child.stdout.take().expect("piped stdout");
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Watcher {
            child,
            lines,
            stderr,
        }
    }

    pub fn stderr(&self) -> String {
        read(&self.stderr)
    }

    /// Fails the test if watch.py has exited.
    pub fn check_running(&mut self) {
        if let Ok(Some(status)) = self.child.try_wait() {
            panic!("watch.py exited ({status}):\n{}", self.stderr());
        }
    }

    /// The first `n` lines, or a failure after `limit`.
    pub fn take(&mut self, n: usize, limit: Duration) -> Vec<String> {
        let deadline = Instant::now() + limit;
        let mut got = Vec::with_capacity(n);
        while got.len() < n {
            let left = deadline.saturating_duration_since(Instant::now());
            match self
                .lines
                .recv_timeout(left.min(Duration::from_millis(200)))
            {
                Ok(line) => got.push(line),
                Err(mpsc::RecvTimeoutError::Timeout) if Instant::now() < deadline => {}
                Err(_) => panic!(
                    "watch.py printed {} of {n} lines within {limit:?}; stderr:\n{}",
                    got.len(),
                    self.stderr()
                ),
            }
        }
        got
    }

    /// SIGINT, then the exit status and every line printed after those taken.
    pub fn interrupt(&mut self, limit: Duration) -> (ExitStatus, Vec<String>) {
        crate::support::send_signal(self.child.id(), libc::SIGINT);
        let deadline = Instant::now() + limit;
        let status = loop {
            if let Some(status) = self.child.try_wait().expect("polling watch.py") {
                break status;
            }
            assert!(
                Instant::now() < deadline,
                "watch.py did not end within {limit:?} of SIGINT:\n{}",
                self.stderr()
            );
            std::thread::sleep(Duration::from_millis(20));
        };
        // The reader thread ends at EOF; what it sent before is still queued.
        let mut rest = Vec::new();
        while let Ok(line) = self.lines.recv_timeout(Duration::from_secs(5)) {
            rest.push(line);
        }
        (status, rest)
    }
}

/// One line of watch.py, its floats read from the line's own text (Rust's parser is
/// exact; Python wrote each with repr, which reads back to the same f64).
#[derive(Debug, Clone, PartialEq)]
pub struct Seen {
    pub run: Option<String>,
    pub agent: usize,
    pub instant: u64,
    pub initial: bool,
    pub events: u64,
    pub state: Vec<f64>,
    pub comp: Vec<f64>,
    pub sent_unix_ns: u64,
    pub source: Option<String>,
    pub payload: Option<Vec<u8>>,
}

/// The numbers of the JSON array `"field": [...]` in `line`, parsed from their text.
fn floats(line: &str, field: &str) -> Vec<f64> {
    let start = format!("\"{field}\": [");
    let at = line
        .find(&start)
        .unwrap_or_else(|| panic!("no {field} in {line}"))
        + start.len();
    let end = at + line[at..].find(']').expect("a closing bracket");
    line[at..end]
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap_or_else(|e| panic!("{field}: {s:?}: {e}")))
        .collect()
}

pub fn hex(text: &str) -> Vec<u8> {
    let digits: Vec<u8> = text.bytes().filter(|b| b.is_ascii_hexdigit()).collect();
    assert_eq!(digits.len() % 2, 0, "odd hex: {text}");
    digits
        .chunks(2)
        .map(|p| u8::from_str_radix(std::str::from_utf8(p).expect("ascii"), 16).expect("hex"))
        .collect()
}

pub fn parse(line: &str) -> Seen {
    let v: Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"));
    let int = |f: &str| {
        v[f].as_u64()
            .unwrap_or_else(|| panic!("{f} is no integer: {line}"))
    };
    Seen {
        run: v["run"].as_str().map(str::to_owned),
        agent: int("agent") as usize,
        instant: int("instant"),
        initial: v["initial"].as_bool().expect("initial"),
        events: int("events"),
        state: floats(line, "state"),
        comp: floats(line, "comp"),
        sent_unix_ns: int("sent_unix_ns"),
        source: v["source"].as_str().map(str::to_owned),
        payload: v["payload"].as_str().map(hex),
    }
}
