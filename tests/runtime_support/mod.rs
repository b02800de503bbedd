//! Helpers of the integration tests (runtime, monitor, reference): running the
//! `coordinator` binary with deadlines, polling `run.json` for the swarm's state,
//! reading reports, and looking at /proc; `hosts` makes network namespaces and runs
//! host daemons, `certs` makes TLS certificates.
//! Every wait here has a deadline; a child the test started is killed if the test
//! fails (its guard's Drop).

#![allow(dead_code)]

pub mod certs;
pub mod hosts;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use report::Report;
use serde_json::Value;

/// The rows of Table 2 (Case 1) and Table 3 (Case 2), as scenario names.
pub const CASE1: [&str; 6] = [
    "nominal",
    "rotation",
    "scale-up",
    "shear",
    "coplanar",
    "combination",
];
pub const CASE2: [&str; 6] = [
    "nominal",
    "rotation",
    "scale-up",
    "shear",
    "colinear",
    "combination",
];

/// The states of `run.json`, in order.
const STATES: [&str; 4] = ["starting", "spawned", "running", "finished"];

/// Swarms must not run concurrently on a 2-core machine.
static SWARM: Mutex<()> = Mutex::new(());

pub fn serial() -> MutexGuard<'static, ()> {
    SWARM.lock().unwrap_or_else(|e| e.into_inner())
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub fn config(name: &str) -> PathBuf {
    repo().join("configs").join(name)
}

pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_coordinator")
}

/// A copy of `configs/<name>` in `dir` with `simulation.duration` replaced.
pub fn with_duration(name: &str, duration: f64, dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(config(name)).expect("reading the config");
    let mut replaced = false;
    let out: Vec<String> = text
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("duration =") {
                replaced = true;
                format!("duration = {duration:?}")
            } else {
                l.to_owned()
            }
        })
        .collect();
    assert!(replaced, "{name} has no `duration =` line");
    let stem = name.trim_end_matches(".toml");
    let path = dir.join(format!("{stem}.toml"));
    std::fs::write(&path, out.join("\n") + "\n").expect("writing the config copy");
    path
}

/// A started `coordinator` process, killed on drop if still running.
pub struct Coordinator {
    pub child: Child,
    pub out: PathBuf,
    pub started: Instant,
}

impl Drop for Coordinator {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// What a finished coordinator left.
pub struct Finished {
    pub status: ExitStatus,
    pub stdout: String,
    pub stderr: String,
    pub elapsed: Duration,
}

impl Coordinator {
    /// `coordinator <args…> --out <out>`, stdout and stderr to files in `out`.
    pub fn start(args: &[&str], out: &Path) -> Coordinator {
        Coordinator::start_with(Command::new(bin()), args, out)
    }

    /// [`Coordinator::start`] inside the network namespace `ns`.
    pub fn start_in(ns: &str, args: &[&str], out: &Path) -> Coordinator {
        Coordinator::start_with(hosts::Lan::command(ns, &[]), args, out)
    }

    fn start_with(mut cmd: Command, args: &[&str], out: &Path) -> Coordinator {
        std::fs::create_dir_all(out).expect("creating the output dir");
        let stdout = std::fs::File::create(out.join("stdout.txt")).expect("stdout file");
        let stderr = std::fs::File::create(out.join("stderr.txt")).expect("stderr file");
        let child = cmd
            .args(args)
            .arg("--out")
            .arg(out)
            .stdin(Stdio::null())
            .stdout(stdout)
            .stderr(stderr)
            .spawn()
            .expect("starting the coordinator");
        Coordinator {
            child,
            out: out.to_path_buf(),
            started: Instant::now(),
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Waits for the exit, failing the test after `limit`.
    pub fn wait(&mut self, limit: Duration) -> Finished {
        let deadline = Instant::now() + limit;
        loop {
            if let Some(status) = self.child.try_wait().expect("polling the coordinator") {
                return Finished {
                    status,
                    stdout: read(&self.out.join("stdout.txt")),
                    stderr: read(&self.out.join("stderr.txt")),
                    elapsed: self.started.elapsed(),
                };
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!(
                    "the coordinator did not finish within {limit:?}\nstderr:\n{}",
                    read(&self.out.join("stderr.txt"))
                );
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Polls `run.json` until `state` is `want` or a later one (a short state may pass
    /// between two polls); fails after `limit`, or if the coordinator exits first.
    pub fn wait_state(&mut self, want: &str, limit: Duration) -> Value {
        let deadline = Instant::now() + limit;
        loop {
            if let Ok(text) = std::fs::read_to_string(self.out.join("run.json")) {
                if let Ok(v) = serde_json::from_str::<Value>(&text) {
                    let reached = |s: &str| STATES.iter().position(|x| *x == s);
                    if let (Some(now), Some(w)) =
                        (v["state"].as_str().and_then(reached), reached(want))
                    {
                        if now >= w {
                            return v;
                        }
                    }
                }
            }
            if let Ok(Some(status)) = self.child.try_wait() {
                panic!(
                    "the coordinator exited ({status}) before state {want:?}\nstderr:\n{}",
                    read(&self.out.join("stderr.txt"))
                );
            }
            assert!(
                Instant::now() < deadline,
                "no state {want:?} within {limit:?}"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

/// `&str`s of owned arguments.
/// `coordinator generate --agents n --seed seed --duration secs` into `dir`
/// (`generated-<n>.toml`); the test fails naming generate's error.
pub fn generate(dir: &Path, n: usize, seed: u64, secs: f64) -> PathBuf {
    let path = dir.join(format!("generated-{n}.toml"));
    let out = Command::new(bin())
        .args([
            "generate",
            "--agents",
            &n.to_string(),
            "--seed",
            &seed.to_string(),
        ])
        .args(["--duration", &secs.to_string(), "--force", "-o"])
        .arg(&path)
        .output()
        .expect("running coordinator generate");
    assert!(
        out.status.success(),
        "generate failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    path
}

pub fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

pub fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_default()
}

/// Runs the coordinator binary with `args` (10 s deadline); its exit code and stderr.
pub fn exit_of(args: &[&str], dir: &Path) -> (Option<i32>, String) {
    let err = dir.join("exit-stderr.txt");
    let mut child = Command::new(bin())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&err).expect("stderr file"))
        .spawn()
        .expect("starting the coordinator");
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        if let Some(status) = child.try_wait().expect("polling") {
            return (status.code(), read(&err));
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("coordinator {args:?} did not exit within 10 s");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// `args` fail (exit 1, or clap's 2 for a usage error) with every one of `needles`
/// in the message.
pub fn fails_with(args: &[&str], dir: &Path, code: i32, needles: &[&str]) {
    let (got, stderr) = exit_of(args, dir);
    assert_eq!(got, Some(code), "{args:?}: {stderr}");
    for n in needles {
        assert!(stderr.contains(n), "{args:?}: no {n:?} in:\n{stderr}");
    }
}

/// Runs a coordinator to its end and requires success.
pub fn run_ok(args: &[&str], out: &Path, limit: Duration) -> Finished {
    let mut c = Coordinator::start(args, out);
    let f = c.wait(limit);
    assert!(
        f.status.success(),
        "coordinator {args:?} failed ({}):\nstdout:\n{}\nstderr:\n{}",
        f.status,
        f.stdout,
        f.stderr
    );
    f
}

/// `coordinator simulate <config> --scenario S --out DIR --quiet`.
pub fn simulate(config: &Path, scenario: &str, out: &Path) {
    simulate_with(config, scenario, out, &[]);
}

/// [`simulate`] with `extra` arguments (e.g. the channel-model flags).
pub fn simulate_with(config: &Path, scenario: &str, out: &Path, extra: &[&str]) {
    let output = Command::new(bin())
        .arg("simulate")
        .arg(config)
        .args(["--scenario", scenario, "--quiet", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .expect("running coordinator simulate");
    assert!(
        output.status.success(),
        "simulate failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
}

pub fn report(dir: &Path, scenario: &str) -> Report {
    let path = dir.join(scenario).join("report.json");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("parsing {}: {e}", path.display()))
}

/// Pids in `run.json`'s `agent_pids`.
pub fn agent_pids(run: &Value) -> Vec<u32> {
    run["agent_pids"]
        .as_array()
        .expect("agent_pids")
        .iter()
        .map(|p| p.as_u64().expect("a pid") as u32)
        .collect()
}

/// Whether `pid` is a live (not zombie) process.
pub fn alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Err(_) => false,
        // `pid (comm) S …`: the state follows the last ')'.
        Ok(stat) => stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().next())
            .is_some_and(|state| state != "Z" && state != "X"),
    }
}

/// Waits until none of `pids` is alive; returns how long it took.
pub fn wait_gone(pids: &[u32], limit: Duration) -> Duration {
    let start = Instant::now();
    loop {
        let left: Vec<u32> = pids.iter().copied().filter(|&p| alive(p)).collect();
        if left.is_empty() {
            return start.elapsed();
        }
        assert!(
            start.elapsed() < limit,
            "agent processes {left:?} still alive after {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

pub fn send_signal(pid: u32, sig: i32) {
    // SAFETY: kill(2) with a pid this test read from the coordinator; no memory involved.
    let rc = unsafe { libc::kill(pid as i32, sig) };
    assert_eq!(rc, 0, "kill({pid}, {sig}) failed");
}
