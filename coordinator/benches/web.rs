//! `cargo bench -p coordinator --bench web [-- N]`: does the live view keep up?
//!
//! 1. A real-time run of N generated agents (default 100; 10 s at 100 ticks/s) with
//!    `--web`, a client on `/events` that counts the frames it gets while the run
//!    goes, their age at arrival (now − the frame's build time) and size; and the
//!    coordinator's CPU over the run, beside the same run without `--web`.
//! 2. In process, the aggregation alone at 1000 agents: the cost of filing one sample
//!    and of building and serializing one frame, hence the share of a core the view
//!    needs at 10 samples/s per agent and its refresh period for that size.
//!
//! Prints the figures; asserts only that the runs succeed.

#[allow(dead_code)]
mod support;

use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use coordinator::web::layout::{plan_named, Layout, LayoutInfo};
use coordinator::web::live::period_for;
use coordinator::web::state::WebState;
use support::{json, median};

fn coordinator() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_coordinator"));
    c.current_dir(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".."))
        .stdin(Stdio::null());
    c
}

/// CPU seconds (user + system) of `pid` from /proc.
fn cpu_of(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .map_or(vec![], |(_, r)| r.split_whitespace().collect());
    // utime and stime are fields 14 and 15 of stat, 12 and 13 after the command.
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    // SAFETY: sysconf has no memory effects.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    (ticks(11) + ticks(12)) / hz
}

struct Killed(Child);
impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn wait_json(
    path: &Path,
    limit: Duration,
    ok: impl Fn(&serde_json::Value) -> bool,
) -> serde_json::Value {
    let deadline = Instant::now() + limit;
    loop {
        if let Ok(v) = json(path) {
            if ok(&v) {
                return v;
            }
        }
        assert!(
            Instant::now() < deadline,
            "{} not ready in {limit:?}",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The coordinator's CPU seconds while its plan was running, and for how long.
fn run_cpu(config: &Path, out: &Path, web: bool) -> (f64, f64, Option<String>, Killed) {
    let mut c = coordinator();
    c.arg("run")
        .arg(config)
        .args([
            "--scenario",
            "nominal",
            "--mode",
            "realtime",
            "--quiet",
            "--out",
        ])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    if web {
        c.args(["--web", "--web-linger", "0"]);
    }
    let child = Killed(c.spawn().expect("starting the coordinator"));
    let pid = child.0.id();
    let run_json = out.join("run.json");
    let info = wait_json(&run_json, Duration::from_secs(120), |v| {
        v["state"] != "starting"
    });
    let url = info["web"].as_str().map(str::to_owned);
    wait_json(&run_json, Duration::from_secs(120), |v| {
        v["state"] == "running"
    });
    let (c0, t0) = (cpu_of(pid), Instant::now());
    wait_json(&run_json, Duration::from_secs(120), |v| {
        v["state"] == "finished"
    });
    (cpu_of(pid) - c0, t0.elapsed().as_secs_f64(), url, child)
}

/// What the client saw of the frames while the run was going.
#[derive(Default)]
struct Seen {
    arrivals: Vec<f64>,
    ages_ms: Vec<f64>,
    bytes: Vec<f64>,
}

fn read_frames(url: &str) -> std::thread::JoinHandle<Seen> {
    let addr = url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .to_owned();
    std::thread::spawn(move || {
        let mut seen = Seen::default();
        let Ok(mut s) = TcpStream::connect(&addr) else {
            return seen;
        };
        let _ = s.set_read_timeout(Some(Duration::from_secs(30)));
        let _ = write!(s, "GET /events HTTP/1.0\r\nHost: {addr}\r\n\r\n");
        let t0 = Instant::now();
        let mut frame = false;
        for line in BufReader::new(s).lines().map_while(Result::ok) {
            if let Some(k) = line.strip_prefix("event: ") {
                frame = k == "frame";
            } else if let Some(data) = line.strip_prefix("data: ") {
                if !frame {
                    continue;
                }
                let Ok(v) = serde_json::from_str::<serde_json::Value>(data) else {
                    continue;
                };
                if v["phase"] == "running" {
                    let built = v["built_unix_ms"].as_f64().unwrap_or(0.0);
                    seen.arrivals.push(t0.elapsed().as_secs_f64());
                    seen.ages_ms.push(net::unix_ns() as f64 / 1e6 - built);
                    seen.bytes.push(data.len() as f64);
                } else if v["phase"] == "finished" {
                    break;
                }
            }
        }
        seen
    })
}

fn p99(xs: &mut [f64]) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs.get(((xs.len().max(1) - 1) as f64 * 0.99).round() as usize)
        .copied()
        .unwrap_or(f64::NAN)
}

fn live(n: usize, tmp: &Path) {
    let config = tmp.join(format!("web-{n}.toml"));
    support::generate(coordinator(), n, &[], &config).expect("generate");
    let (cpu_plain, run_plain, _, plain) = run_cpu(&config, &tmp.join("plain"), false);
    drop(plain);
    let out = tmp.join("web");
    let (cpu_web, run_web, reader, child) = {
        // Attach the client as soon as the URL is in run.json, before the run starts.
        let mut c = coordinator();
        c.arg("run")
            .arg(&config)
            .args([
                "--scenario",
                "nominal",
                "--mode",
                "realtime",
                "--quiet",
                "--out",
            ])
            .arg(&out)
            .args(["--web", "--web-linger", "0"])
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        let child = Killed(c.spawn().expect("starting the coordinator"));
        let pid = child.0.id();
        let run_json = out.join("run.json");
        let info = wait_json(&run_json, Duration::from_secs(120), |v| {
            v["web"].is_string()
        });
        let url = info["web"].as_str().unwrap_or_default().to_owned();
        let reader = read_frames(&url);
        wait_json(&run_json, Duration::from_secs(120), |v| {
            v["state"] == "running"
        });
        let (c0, t0) = (cpu_of(pid), Instant::now());
        wait_json(&run_json, Duration::from_secs(120), |v| {
            v["state"] == "finished"
        });
        (cpu_of(pid) - c0, t0.elapsed().as_secs_f64(), reader, child)
    };
    let mut seen = reader.join().unwrap_or_default();
    drop(child);
    let span = match (seen.arrivals.first(), seen.arrivals.last()) {
        (Some(a), Some(b)) if b > a => b - a,
        _ => f64::NAN,
    };
    let fps = (seen.arrivals.len().max(1) - 1) as f64 / span;
    let mut gaps: Vec<f64> = seen
        .arrivals
        .windows(2)
        .map(|w| 1e3 * (w[1] - w[0]))
        .collect();
    let max_gap = gaps.iter().copied().fold(0.0, f64::max);
    println!(
        "n = {n}, real time (10 s at 100 ticks/s): the client got {} frames while running, \
         {fps:.1} frames/s (median gap {:.0} ms, longest {max_gap:.0} ms); frame age at \
         arrival p50 {:.1} ms, p99 {:.1} ms; {:.1} kB per frame",
        seen.arrivals.len(),
        median(&mut gaps),
        median(&mut seen.ages_ms.clone()),
        p99(&mut seen.ages_ms),
        median(&mut seen.bytes) / 1e3,
    );
    println!(
        "n = {n}: coordinator CPU while running {:.0} % of a core with --web ({cpu_web:.2} s \
         in {run_web:.1} s), {:.0} % without ({cpu_plain:.2} s in {run_plain:.1} s)",
        100.0 * cpu_web / run_web,
        100.0 * cpu_plain / run_plain,
    );
}

/// The aggregation alone: filing samples and building frames for `n` agents.
fn aggregation(n: usize, tmp: &Path) {
    let config = tmp.join(format!("agg-{n}.toml"));
    support::generate(coordinator(), n, &[], &config).expect("generate");
    let swarm = Arc::new(design::config::Swarm::load(&config).expect("the generated file"));
    let plan = plan_named(&swarm, "nominal").expect("a nominal plan");
    let plans = vec![plan.name.clone()];
    let layout = Layout::of(
        &swarm,
        &plan,
        &LayoutInfo {
            run: "bench",
            config: "bench",
            mode: "realtime",
            plan_index: 0,
            plans: &plans,
            positions: "synthetic",
        },
    );
    let d = swarm.system.dim();
    let mut st = WebState::new(Arc::clone(&swarm), plan, layout);
    let state: Vec<f64> = (0..d).map(|j| j as f64 * 0.5).collect();
    // 10 samples per agent per second for 5 s of virtual time.
    let samples = n * 50;
    let t = Instant::now();
    for s in 0..samples {
        let id = s % n + 1;
        let k = (s / n) as u64 + 1;
        st.on_sample(id, k, false, k, &state, s as f64 / (10 * n) as f64);
    }
    let per_sample_us = t.elapsed().as_secs_f64() * 1e6 / samples as f64;
    let frames = 50;
    let t = Instant::now();
    let mut bytes = 0;
    for f in 0..frames {
        let frame = st.frame(5.0 + f as f64 * 0.1, 0, 100);
        bytes = serde_json::to_string(&frame).map_or(0, |s| s.len());
    }
    let per_frame = t.elapsed() / frames;
    let period = period_for(n, per_frame);
    let share =
        (per_sample_us * 1e-6 * 10.0 * n as f64) + per_frame.as_secs_f64() / period.as_secs_f64();
    println!(
        "n = {n}, aggregation in process: {per_sample_us:.2} µs per sample, {:.2} ms per frame \
         ({:.0} kB); refresh every {} ms; at 10 samples/s per agent the view needs {:.1} % \
         of a core",
        per_frame.as_secs_f64() * 1e3,
        bytes as f64 / 1e3,
        period.as_millis(),
        100.0 * share
    );
}

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() { vec![100] } else { sizes };
    let tmp = tempfile::tempdir().expect("tempdir");
    for &n in &sizes {
        live(n, tmp.path());
    }
    for n in [100, 1000] {
        aggregation(n, tmp.path());
    }
}
