//! `cargo bench -p coordinator --bench swarm`: figures of the process-per-agent
//! runtime, measured by driving the `coordinator` binary as a user would.
//!
//! 1. lockstep instants per second for Case 1 (10 agent processes);
//! 2. time from the first spawn to every liveliness token, for 10 agents (Case 1) and
//!    100 agents (a generic 3-D formation from `design::stress`);
//! 3. publish-to-receive latency of the samples in real-time mode, beside the raw
//!    zenoh round trip between two clients of the same router, measured during the
//!    same run.
//!
//! Prints medians and ratios. Not a test: nothing is asserted.

mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use support::{json, median, report};

use design::config::Swarm;

const REPEATS: usize = 3;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The q-quantile of `xs` by the project's one rule (`control::stats`); NaN when empty.
fn quantile(xs: &mut [f64], q: f64) -> f64 {
    xs.sort_by(f64::total_cmp);
    control::stats::quantile(xs, q).unwrap_or(f64::NAN)
}

/// `coordinator run <args> --out <out> --quiet`, to completion.
fn run(args: &[&str], out: &Path) -> Result<(), String> {
    let output = Command::new(env!("CARGO_BIN_EXE_coordinator"))
        .arg("run")
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("starting the coordinator: {e}"))?;
    if output.status.success() {
        Ok(())
    } else {
        Err(format!(
            "coordinator run {args:?}: {}",
            String::from_utf8_lossy(&output.stderr)
        ))
    }
}

/// (steps / run_s, ready_ms) of every plan directory under `out`.
fn plan_timings(out: &Path) -> Result<Vec<(f64, f64)>, String> {
    let mut v = Vec::new();
    let entries = std::fs::read_dir(out).map_err(|e| e.to_string())?;
    for entry in entries.flatten() {
        let dir = entry.path();
        if !dir.join("runtime.json").exists() {
            continue;
        }
        let t = json(&dir.join("runtime.json"))?;
        let r = report(&dir.join("report.json"))?;
        let run_s = t["run_s"].as_f64().unwrap_or(f64::NAN);
        let ready = t["ready_ms"].as_f64().unwrap_or(f64::NAN);
        v.push((r.steps as f64 / run_s, ready));
    }
    Ok(v)
}

/// A TOML config of `n` agents on `stacked_formation(n, 3, seed)` with Case 1's
/// system, its stress computed once here (not by each of the n agent processes).
fn generic_config(n: usize, duration: f64) -> Result<String, String> {
    use std::fmt::Write;
    let dp = 3;
    let (pos, edges) = design::stress::stacked_formation(n, dp, 7);
    let leaders: Vec<usize> = (0..=dp).collect();
    let stress = design::stress::design_stress_with(
        design::stress::StressMethod::Auto,
        &pos,
        &edges,
        &leaders,
    )
    .map_err(|e| format!("designing the {n}-agent stress: {e}"))?;
    let row = |xs: &mut dyn Iterator<Item = f64>| {
        let v: Vec<String> = xs.map(|x| format!("{x:?}")).collect();
        format!("[{}]", v.join(", "))
    };
    let mut s = String::new();
    let _ = writeln!(s, "name = \"generic-{n}\"");
    s.push_str(
        "[system]\nA = [[1.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 1.0]]\n\
         B = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [-1.0, 1.0, 1.0]]\n\
         R1 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n\n[formation]\n",
    );
    let nominal: Vec<String> = (0..n)
        .map(|i| row(&mut (0..dp).map(|a| pos[(i, a)])))
        .collect();
    let _ = writeln!(s, "nominal = [{}]", nominal.join(", "));
    let ls: Vec<String> = leaders.iter().map(|l| (l + 1).to_string()).collect();
    let _ = writeln!(s, "leaders = [{}]", ls.join(", "));
    let es: Vec<String> = edges
        .iter()
        .map(|(i, j)| format!("[{}, {}]", i + 1, j + 1))
        .collect();
    let _ = writeln!(s, "edges = [{}]", es.join(", "));
    let _ = writeln!(
        s,
        "stress_weights = {}",
        row(&mut stress.weights.iter().copied())
    );
    let _ = write!(
        s,
        "\n[trigger]\nleader = {{ mu = 1.0, varpi = 1.0 }}\nfollower = {{ mu = 1.0, varpi = 1.0 }}\n\n\
         [adaptive]\ngamma0 = 6.0\nvarphi0 = 6.0\nphi0 = 6.0\nd0 = 6.0\n\n\
         [simulation]\ndt = 0.01\nduration = {duration:?}\n\n[initial]\nseed = 1\nrange = [-5.0, 5.0]\n\n\
         [[scenario]]\nname = \"nominal\"\nGamma = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n\
         b = [0.0, 0.0, 0.0]\n"
    );
    Ok(s)
}

/// Round trips between two zenoh clients of the router at `endpoint`, in µs: back to
/// back, then paced (one per `gap`, as sparse as the samples of a real-time run).
fn zenoh_round_trips(
    endpoint: &str,
    count: usize,
    gap: Duration,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let rt = net::runtime(1).map_err(|e| e.to_string())?;
    rt.block_on(async {
        let open = || async {
            let c = net::client_config(endpoint, 5000).map_err(|e| e.to_string())?;
            net::open(c).await.map_err(|e| e.to_string())
        };
        let (a, b) = (open().await?, open().await?);
        let id = std::process::id();
        let (ping, pong) = (format!("bench/{id}/ping"), format!("bench/{id}/pong"));
        let echo = net::declare_publisher(&b, pong.clone())
            .await
            .map_err(|e| e.to_string())?;
        let _echo_sub = b
            .declare_subscriber(ping.clone())
            .callback(move |s| {
                use zenoh::Wait;
                let _ = echo.put(s.payload().to_bytes().into_owned()).wait();
            })
            .await
            .map_err(|e| e.to_string())?;
        let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
        let _pong_sub = a
            .declare_subscriber(pong)
            .callback(move |_| {
                let _ = tx.send(Instant::now());
            })
            .await
            .map_err(|e| e.to_string())?;
        let publisher = net::declare_publisher(&a, ping)
            .await
            .map_err(|e| e.to_string())?;
        let deadline = Instant::now() + Duration::from_secs(5);
        while !publisher
            .matching_status()
            .await
            .map(|m| m.matching())
            .unwrap_or(false)
        {
            if Instant::now() > deadline {
                return Err("the echo subscriber never matched".to_owned());
            }
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        let payload = vec![0u8; 90];
        let mut back_to_back = Vec::with_capacity(count);
        let mut paced = Vec::with_capacity(count / 10);
        for i in 0..count + 100 + count / 10 {
            let is_paced = i >= count + 100;
            if is_paced {
                tokio::time::sleep(gap).await;
            }
            let sent = Instant::now();
            publisher
                .put(payload.clone())
                .await
                .map_err(|e| e.to_string())?;
            let got = tokio::time::timeout(Duration::from_secs(2), rx.recv())
                .await
                .map_err(|_| "an echo was lost".to_owned())?
                .ok_or("echo channel closed")?;
            let us = (got - sent).as_secs_f64() * 1e6;
            if is_paced {
                paced.push(us);
            } else if i >= 100 {
                back_to_back.push(us);
            }
        }
        let _ = a.close().await;
        let _ = b.close().await;
        Ok((back_to_back, paced))
    })
}

fn lockstep_case1(tmp: &Path) -> Result<(), String> {
    let cfg = repo().join("configs/case1-state.toml");
    let cfg = cfg.to_string_lossy().into_owned();
    let mut rates = Vec::new();
    let mut ready = Vec::new();
    for r in 0..REPEATS {
        let out = tmp.join(format!("case1-{r}"));
        run(&[&cfg, "--scenario", "all"], &out)?;
        for (rate, ms) in plan_timings(&out)? {
            rates.push(rate);
            ready.push(ms);
        }
    }
    println!(
        "lockstep, Case 1 (10 agents): median {:.0} instants/s over {} plans (min {:.0}, max {:.0})",
        median(&mut rates),
        rates.len(),
        rates.iter().copied().fold(f64::INFINITY, f64::min),
        rates.iter().copied().fold(0.0, f64::max)
    );
    println!(
        "spawn → every liveliness token, 10 agents: median {:.1} ms over {} swarms",
        median(&mut ready),
        ready.len()
    );
    Ok(())
}

fn hundred_agents(tmp: &Path) -> Result<(), String> {
    let t = Instant::now();
    let text = generic_config(100, 1.0)?;
    let path = tmp.join("generic-100.toml");
    std::fs::write(&path, text).map_err(|e| e.to_string())?;
    let swarm = Swarm::load(&path).map_err(|e| e.to_string())?;
    println!(
        "100-agent formation: {} edges, stress designed and config checked in {:.2} s",
        swarm.edges.len(),
        t.elapsed().as_secs_f64()
    );
    let cfg = path.to_string_lossy().into_owned();
    let mut ready = Vec::new();
    let mut rates = Vec::new();
    for r in 0..REPEATS {
        let out = tmp.join(format!("g100-{r}"));
        run(&[&cfg, "--scenario", "nominal"], &out)?;
        for (rate, ms) in plan_timings(&out)? {
            rates.push(rate);
            ready.push(ms);
        }
    }
    println!(
        "spawn → every liveliness token, 100 agents: median {:.0} ms over {} swarms",
        median(&mut ready),
        ready.len()
    );
    println!(
        "lockstep, 100 agents: median {:.0} instants/s",
        median(&mut rates)
    );
    Ok(())
}

fn realtime_latency(tmp: &Path) -> Result<(), String> {
    let cfg = repo().join("configs/case1-state.toml");
    let cfg = cfg.to_string_lossy().into_owned();
    let out = tmp.join("rt");
    let mut child = Command::new(env!("CARGO_BIN_EXE_coordinator"))
        .args([
            "run",
            &cfg,
            "--scenario",
            "nominal",
            "--mode",
            "realtime",
            "--speedup",
            "1",
        ])
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| e.to_string())?;
    let deadline = Instant::now() + Duration::from_secs(20);
    let endpoint = loop {
        if let Ok(v) = json(&out.join("run.json")) {
            if v["state"] == "running" {
                break v["endpoint"].as_str().unwrap_or_default().to_owned();
            }
        }
        if Instant::now() > deadline || matches!(child.try_wait(), Ok(Some(_))) {
            let _ = child.kill();
            let _ = child.wait();
            return Err("the real-time run did not start".to_owned());
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    // During the run (10 s of wall time), on the same router.
    let rtts = zenoh_round_trips(&endpoint, 2000, Duration::from_millis(10));
    let status = child.wait().map_err(|e| e.to_string())?;
    let (mut rtts, mut paced) = rtts?;
    if !status.success() {
        return Err(format!("the real-time run failed: {status}"));
    }
    let r = report(&out.join("nominal").join("report.json"))?;
    let mut p50: Vec<f64> = r
        .agents
        .iter()
        .filter_map(|a| a.wire.as_ref().and_then(|w| w.latency_p50_us))
        .collect();
    let mut p99: Vec<f64> = r
        .agents
        .iter()
        .filter_map(|a| a.wire.as_ref().and_then(|w| w.latency_p99_us))
        .collect();
    let overruns: u64 = r
        .agents
        .iter()
        .filter_map(|a| a.wire.as_ref().and_then(|w| w.tick_overruns))
        .sum();
    let (l50, l99) = (median(&mut p50), median(&mut p99));
    let (r50, r99) = (quantile(&mut rtts, 0.5), quantile(&mut rtts, 0.99));
    let (s50, s99) = (quantile(&mut paced, 0.5), quantile(&mut paced, 0.99));
    let coordinator = json(&out.join("nominal").join("runtime.json"))?;
    let c50 = coordinator["coordinator_latency_p50_us"]
        .as_f64()
        .unwrap_or(f64::NAN);
    let c99 = coordinator["coordinator_latency_p99_us"]
        .as_f64()
        .unwrap_or(f64::NAN);
    println!(
        "real time, Case 1 (10 agents, 1 tick per 10 ms): sample latency publish→receive, \
         median over agents: p50 {l50:.0} µs, p99 {l99:.0} µs; {overruns} tick overruns"
    );
    println!(
        "  the same samples at the coordinator (one hop, agent → router): p50 {c50:.0} µs, p99 {c99:.0} µs"
    );
    println!(
        "raw zenoh round trip, two clients of the same router, same run: back to back p50 {r50:.0} µs, \
         p99 {r99:.0} µs; one per 10 ms p50 {s50:.0} µs, p99 {s99:.0} µs"
    );
    println!(
        "ratio sample latency / raw one way (RTT/2): back to back p50 {:.1}×, p99 {:.1}×; \
         paced p50 {:.1}×, p99 {:.1}×",
        l50 / (r50 / 2.0),
        l99 / (r99 / 2.0),
        l50 / (s50 / 2.0),
        l99 / (s99 / 2.0)
    );
    Ok(())
}

fn main() {
    // `cargo bench` passes `--bench`; any other argument selects sections by name
    // (`cargo bench -p coordinator --bench swarm -- latency`).
    let filters: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let tmp = match tempfile::tempdir() {
        Ok(t) => t,
        Err(e) => {
            eprintln!("swarm bench: temp dir: {e}");
            std::process::exit(1);
        }
    };
    let mut failed = false;
    for (name, f) in [
        (
            "lockstep",
            lockstep_case1 as fn(&Path) -> Result<(), String>,
        ),
        ("100 agents", hundred_agents),
        ("real-time latency", realtime_latency),
    ] {
        if !filters.is_empty() && !filters.iter().any(|f| name.contains(f.as_str())) {
            continue;
        }
        if let Err(e) = f(tmp.path()) {
            eprintln!("swarm bench: {name}: {e}");
            failed = true;
        }
    }
    if failed {
        std::process::exit(1);
    }
}
