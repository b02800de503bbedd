//! `cargo bench -p coordinator --bench hosts`: what spreading a swarm over host
//! daemons costs, beside the same swarm on one host measured in the same run (the
//! floor). Both "hosts" are `coordinator host` processes on this machine, each with
//! its own router joined to the coordinator's over loopback, so the figures show the
//! extra router hop and the extra processes, not a physical network.
//!
//! 1. lockstep instants per second, Case 1, all six plans: one host vs two hosts;
//! 2. real time (one tick per 10 ms), Case 1 nominal: sample latency p50 / p99 per
//!    host pair, beside the one-host run's (median over agents).
//!
//! Prints medians and ratios. Not a test: nothing is asserted.

mod support;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use support::{json, median, report};

const REPEATS: usize = 2;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_coordinator")
}

fn config() -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/case1-state.toml");
    p.to_string_lossy().into_owned()
}

/// Kills its processes on drop.
struct Procs(Vec<Child>);

impl Drop for Procs {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// `coordinator run <args> --out <out> --quiet`, on one host or over two host
/// daemons started here once the coordinator listens.
fn run(args: &[&str], out: &Path, hosts: bool) -> Result<(), String> {
    std::fs::create_dir_all(out).map_err(|e| e.to_string())?;
    let err = out.join("stderr.txt");
    let mut cmd = Command::new(bin());
    cmd.arg("run")
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--quiet");
    if hosts {
        cmd.args(["--hosts", "alpha,beta"]);
    }
    let file = std::fs::File::create(&err).map_err(|e| e.to_string())?;
    let coordinator = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(file)
        .spawn()
        .map_err(|e| format!("starting the coordinator: {e}"))?;
    let mut procs = Procs(vec![coordinator]);
    if hosts {
        let deadline = Instant::now() + Duration::from_secs(20);
        let endpoint = loop {
            let text = std::fs::read_to_string(&err).unwrap_or_default();
            if let Some(ep) = text
                .lines()
                .find(|l| l.contains(" listening on "))
                .and_then(|l| l.rsplit(' ').next())
            {
                break ep.to_owned();
            }
            if Instant::now() > deadline {
                return Err(format!("the coordinator printed no endpoint: {text}"));
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        for name in ["alpha", "beta"] {
            let dir = out.join(format!("host-{name}"));
            let host = Command::new(bin())
                .args(["host", "--name", name, "--connect", &endpoint, "--dir"])
                .arg(&dir)
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .map_err(|e| format!("starting host {name}: {e}"))?;
            procs.0.push(host);
        }
    }
    let deadline = Instant::now() + Duration::from_secs(300);
    loop {
        if let Some(status) = procs.0[0].try_wait().map_err(|e| e.to_string())? {
            if status.success() {
                return Ok(());
            }
            return Err(format!(
                "coordinator run {args:?}: {}",
                std::fs::read_to_string(&err).unwrap_or_default()
            ));
        }
        if Instant::now() > deadline {
            return Err("the run did not finish within 300 s".into());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Instants per second of every plan under `out`.
fn rates(out: &Path) -> Result<Vec<f64>, String> {
    let mut v = Vec::new();
    for entry in std::fs::read_dir(out).map_err(|e| e.to_string())?.flatten() {
        let dir = entry.path();
        if dir.join("runtime.json").exists() {
            let t = json(&dir.join("runtime.json"))?;
            let r = report(&dir.join("report.json"))?;
            v.push(r.steps as f64 / t["run_s"].as_f64().unwrap_or(f64::NAN));
        }
    }
    Ok(v)
}

fn lockstep(tmp: &Path) -> Result<(), String> {
    let cfg = config();
    let (mut one, mut two) = (Vec::new(), Vec::new());
    for r in 0..REPEATS {
        let out = tmp.join(format!("one-{r}"));
        run(&[&cfg, "--scenario", "all"], &out, false)?;
        one.extend(rates(&out)?);
        let out = tmp.join(format!("two-{r}"));
        run(&[&cfg, "--scenario", "all"], &out, true)?;
        two.extend(rates(&out)?);
    }
    let (m1, m2) = (median(&mut one), median(&mut two));
    println!(
        "lockstep, Case 1: one host {m1:.0} instants/s, two host daemons {m2:.0} instants/s \
         (median over {} plans each; two hosts ÷ one host = {:.2})",
        one.len(),
        m2 / m1
    );
    Ok(())
}

fn realtime(tmp: &Path) -> Result<(), String> {
    let cfg = config();
    let args = [cfg.as_str(), "--scenario", "nominal", "--mode", "realtime"];
    let out = tmp.join("rt-one");
    run(&args, &out, false)?;
    let r = report(&out.join("nominal").join("report.json"))?;
    let (mut p50, mut p99): (Vec<f64>, Vec<f64>) = r
        .agents
        .iter()
        .filter_map(|a| a.wire.as_ref())
        .filter_map(|w| Some((w.latency_p50_us?, w.latency_p99_us?)))
        .unzip();
    let (one50, one99) = (median(&mut p50), median(&mut p99));
    println!(
        "real time, Case 1, one host: sample latency p50 {one50:.0} µs / p99 {one99:.0} µs \
         (median over agents)"
    );
    let out = tmp.join("rt-two");
    run(&args, &out, true)?;
    let r = report(&out.join("nominal").join("report.json"))?;
    for p in &r.latency_by_host_pair {
        println!(
            "real time, two host daemons, {} → {}: p50 {:.0} µs / p99 {:.0} µs over {} \
             samples ({:.1}× / {:.1}× one host)",
            p.from_host,
            p.to_host,
            p.p50_us,
            p.p99_us,
            p.samples,
            p.p50_us / one50,
            p.p99_us / one99
        );
    }
    Ok(())
}

fn main() {
    let filters: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let tmp = match tempfile::tempdir() {
        Ok(t) => t,
        Err(e) => {
            eprintln!("hosts bench: temp dir: {e}");
            std::process::exit(1);
        }
    };
    let mut failed = false;
    for (name, f) in [
        ("lockstep", lockstep as fn(&Path) -> Result<(), String>),
        ("real time", realtime),
    ] {
        if !filters.is_empty() && !filters.iter().any(|f| name.contains(f.as_str())) {
            continue;
        }
        if let Err(e) = f(tmp.path()) {
            eprintln!("hosts bench: {name}: {e}");
            failed = true;
        }
    }
    if failed {
        std::process::exit(1);
    }
}
