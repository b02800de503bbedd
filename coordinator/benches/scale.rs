//! `cargo bench -p coordinator --bench scale [-- N ...]`: the runtime at swarm sizes
//! (default 100, 300 and 1000 agents), each figure beside floors measured in the
//! same run and started by this benchmark itself (`floor/`): N bare processes that
//! only wake at the same period (clock_nanosleep to an absolute deadline, no work),
//! and N bare Zenoh clients with the agents' settings that only exchange the swarm's
//! messages (lockstep: answer a broadcast step, publish samples at the swarm's event
//! rate to as many neighbours; real time: tick at the period and publish at that rate).
//!
//! Per size: `generate` (a planar Delaunay formation of double integrators, local
//! stress), `design` time, spawn → ready, lockstep instants per second, and a
//! real-time run (100 ticks/s up to 300 agents, 25 ticks/s above) with tick
//! overruns, sample latency p50/p99, CPU per agent-tick against the floors' CPU, and
//! each agent's memory (peak RSS from getrusage, private and proportional
//! memory sampled mid-run from /proc), each also as a ratio to N processes
//! exchanging the same traffic over plain loopback UDP (`floor/udp.rs`, one wake per
//! message); the lockstep rate beside the bare Zenoh clients' barrier alone (no
//! sample) and the same steps, answers and samples over loopback UDP
//! (`floor/udp_lockstep.rs`). A real-time run the coordinator stops as overloaded is said in its words
//! and tried again at half, a quarter and an eighth of the rate, until one holds: the
//! best rate held at that size. The real-time CPU comparison with the floors is run
//! again in alternating rounds (`rounds/`, 3 in all up to 100 agents, or
//! `AFFINE_SCALE_ROUNDS`), and the median ratio printed. Prints medians and ratios; asserts nothing,
//! except that every event counted on the wire equals the agent's own count.
//!
//! With `AFFINE_BASELINE=/path/to/an/older/coordinator`, each size also runs the
//! same file on that binary and on this build, alternately (`baseline/`), and prints
//! this build ÷ the baseline.

mod baseline;
mod floor;
mod rounds;
mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use support::{json, median, report};

use report::Report;
use serde_json::Value;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The coordinator under test: this package's binary, or `AFFINE_THIS` (e.g. the
/// binary of `cargo build --release`, whose features are not unified with the
/// dev-dependencies the way a bench build's are, to compare like with like).
fn this_build() -> &'static Path {
    static THIS: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    THIS.get_or_init(|| {
        std::env::var_os("AFFINE_THIS")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_coordinator")))
    })
}

fn coordinator() -> Command {
    coordinator_at(this_build())
}

fn coordinator_at(bin: &Path) -> Command {
    let mut c = Command::new(bin);
    c.current_dir(repo()).stdin(Stdio::null());
    c
}

fn check(out: std::process::Output, what: &str) -> Result<(), String> {
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "{what}: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

// ---------------------------------------------------------------------------------
// The swarm.

/// Private and proportional memory (KiB) of a running process, from smaps_rollup.
fn memory_kib(pid: u64) -> Option<(u64, u64)> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/smaps_rollup")).ok()?;
    let field = |name: &str| -> u64 {
        text.lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    };
    Some((
        field("Private_Clean:") + field("Private_Dirty:"),
        field("Pss:"),
    ))
}

/// `coordinator run` on `config`; while it runs, samples the memory of up to 20
/// agents once the run is under way. Returns the report, runtime.json and the
/// medians (private, pss) in KiB.
fn run_swarm(
    config: &Path,
    out: &Path,
    extra: &[&str],
) -> Result<(Report, Value, (f64, f64)), String> {
    run_swarm_with(this_build(), config, out, extra)
}

/// [`run_swarm`] with the coordinator binary `bin`.
fn run_swarm_with(
    bin: &Path,
    config: &Path,
    out: &Path,
    extra: &[&str],
) -> Result<(Report, Value, (f64, f64)), String> {
    let _ = std::fs::remove_dir_all(out);
    let mut child = coordinator_at(bin)
        .arg("run")
        .arg(config)
        .args(["--scenario", "nominal", "--quiet", "--trace-every", "10"])
        .args(extra)
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("starting the coordinator: {e}"))?;
    let mut private = Vec::new();
    let mut pss = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(600);
    while Instant::now() < deadline {
        if child.try_wait().map_err(|e| e.to_string())?.is_some() {
            break;
        }
        if private.is_empty() {
            if let Ok(info) = json(&out.join("run.json")) {
                if info["state"] == "running" {
                    std::thread::sleep(Duration::from_millis(500));
                    let pids = info["agent_pids"].as_array().cloned().unwrap_or_default();
                    for pid in pids
                        .iter()
                        .filter_map(Value::as_u64)
                        .step_by((pids.len() / 20).max(1))
                    {
                        if let Some((p, s)) = memory_kib(pid) {
                            private.push(p as f64);
                            pss.push(s as f64);
                        }
                    }
                }
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let output = child.wait_with_output().map_err(|e| e.to_string())?;
    check(output, &format!("coordinator run {}", config.display()))?;
    let dir = out.join("nominal");
    let r = report(&dir.join("report.json"))?;
    for a in &r.agents {
        let w = a.wire.as_ref().ok_or("no wire figures")?;
        if w.events_counted != w.events_reported {
            return Err(format!(
                "agent {}: {} events counted on the wire, {} reported",
                a.id, w.events_counted, w.events_reported
            ));
        }
    }
    Ok((
        r,
        json(&dir.join("runtime.json"))?,
        (median(&mut private), median(&mut pss)),
    ))
}

fn size(n: usize, tmp: &Path) -> Result<(), String> {
    let config = tmp.join(format!("scale-{n}.toml"));
    let t = Instant::now();
    let said = support::generate(coordinator(), n, &["--duration", "4"], &config)?;
    // "… degree mean 11.13, …": the Zenoh floor's talkers get the same degree.
    let degree = said
        .split("degree mean ")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .and_then(|d| d.trim().parse::<f64>().ok())
        .ok_or_else(|| format!("no mean degree in generate's output: {said}"))?;
    let generate_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    check(
        coordinator()
            .arg("design")
            .arg(&config)
            .stdout(Stdio::null())
            .output()
            .map_err(|e| e.to_string())?,
        "design",
    )?;
    let design_s = t.elapsed().as_secs_f64();
    println!("n = {n}: generate {generate_s:.2} s, design (validation + Riccati + local stress + checks) {design_s:.2} s");

    // Lockstep.
    let (r, rt, _) = run_swarm(&config, &tmp.join(format!("lock-{n}")), &[])?;
    let ready_ms = rt["ready_ms"].as_f64().unwrap_or(f64::NAN);
    let spawn_ms = rt["spawn_ms"].as_f64().unwrap_or(f64::NAN);
    let inst = r.steps as f64 / rt["run_s"].as_f64().unwrap_or(f64::NAN);
    let cpu: f64 = r
        .agents
        .iter()
        .filter_map(|a| a.wire.as_ref())
        .map(|w| w.cpu_s - w.cpu_setup_s)
        .sum();
    let (floor_us, _) = floor::sleepers(
        n,
        Duration::from_nanos((1e9 / inst) as u64),
        (inst * 2.0) as u64,
    )?;
    let per = cpu / (n * r.steps) as f64 * 1e6;
    println!(
        "  lockstep: spawn → ready {ready_ms:.0} ms (spawned in {spawn_ms:.0}); {inst:.1} instants/s; agent CPU {per:.1} µs per agent-instant \
         (start-up apart; floor: {floor_us:.1} µs per wake of {n} sleepers at that rate, {:.1}×)",
        per / floor_us
    );
    let events: u64 = r.agents.iter().map(|a| a.events).sum();
    let every = ((n * r.steps) as f64 / events.max(1) as f64)
        .round()
        .max(1.0) as u64;
    let degree_n = degree.round() as usize;
    floor::lockstep_beside(n, degree_n, r.steps as u64, every, inst, per)?;

    // Real time.
    let speedup = if n <= 300 { 1.0 } else { 0.25 };
    let period = Duration::from_secs_f64(0.01 / speedup);
    let steps = r.steps;
    let bare = floor::zenoh::realtime(n, degree_n, period, steps as u64, every)?;
    println!(
        "  real-time floor, {n} bare Zenoh clients at {:.0} ticks/s, each publishing every {every}th tick \
         to {degree_n} others: overruns {:.2} %, latency p50 {:.0} µs, p99 {:.0} µs; {:.1} µs CPU per tick",
        1.0 / period.as_secs_f64(),
        100.0 * bare.overruns,
        bare.p50_us,
        bare.p99_us,
        bare.cpu_us,
    );
    let udp = floor::udp::realtime(n, degree_n, period, steps as u64, every)?;
    println!(
        "  plain-socket floor, {n} processes over loopback UDP, same ticks and traffic (and an observer), \
         one wake per message: overruns {:.2} %, latency p50 {:.0} µs, p99 {:.0} µs; {:.1} µs CPU per tick; \
         {} of {} samples delivered",
        100.0 * udp.overruns,
        udp.p50_us,
        udp.p99_us,
        udp.cpu_us,
        udp.received,
        udp.sent * degree_n as u64,
    );
    println!(
        "  bare Zenoh ÷ plain UDP: CPU per tick {:.1}×, latency p50 {:.1}×, p99 {:.1}×",
        bare.cpu_us / udp.cpu_us,
        bare.p50_us / udp.p50_us,
        bare.p99_us / udp.p99_us
    );
    // A generous hang timeout: an overloaded machine shows up as overruns and
    // latency in the figures instead of ending the run.
    let speedup_arg = speedup.to_string();
    let rt_args = [
        "--mode",
        "realtime",
        "--speedup",
        &speedup_arg,
        "--hang-timeout-ms",
        "5000",
    ];
    let swarm = run_swarm(&config, &tmp.join(format!("rt-{n}")), &rt_args);
    match swarm {
        Ok((r, rt, mem)) => {
            print_realtime(n, &r, &rt, mem, period, (&bare, &udp))?;
            let first = rounds::Round {
                udp_us: udp.cpu_us,
                bare_us: bare.cpu_us,
                swarm_us: agent_cpu_us(&r),
            };
            rounds::compare(n, first, rounds::rounds(n), |round| {
                // Round 0 ran Zenoh, UDP, swarm; odd rounds run them backwards.
                let order = if round % 2 == 1 { [2, 0, 1] } else { [1, 0, 2] };
                let mut us = [0.0; 3];
                for k in order {
                    us[k] = match k {
                        0 => floor::udp::realtime(n, degree_n, period, steps as u64, every)?.cpu_us,
                        1 => {
                            floor::zenoh::realtime(n, degree_n, period, steps as u64, every)?.cpu_us
                        }
                        _ => {
                            let out = tmp.join(format!("rt-{n}-round{round}"));
                            agent_cpu_us(&run_swarm(&config, &out, &rt_args)?.0)
                        }
                    };
                }
                Ok(rounds::Round {
                    udp_us: us[0],
                    bare_us: us[1],
                    swarm_us: us[2],
                })
            });
        }
        Err(e) => match overload_said(&e) {
            Some(said) => {
                println!(
                    "  real time at {:.0} ticks/s: {said}",
                    1.0 / period.as_secs_f64()
                );
                best_held(n, &config, tmp, speedup);
            }
            None => println!("  real time: the run failed: {e}"),
        },
    }
    if let Some(base) = baseline::binary() {
        baseline::compare(n, this_build(), &base, 3, |bin, tag, f| {
            let (r, rt, _) =
                run_swarm_with(bin, &config, &tmp.join(format!("b-lock-{n}-{tag}")), &[])?;
            let run_s = rt["run_s"].as_f64().unwrap_or(f64::NAN);
            f.instants_per_s.push(r.steps as f64 / run_s);
            f.lock_cpu_us.push(agent_cpu_us(&r));
            let (r, _, _) =
                run_swarm_with(bin, &config, &tmp.join(format!("b-rt-{n}-{tag}")), &rt_args)?;
            f.rt_cpu_us.push(agent_cpu_us(&r));
            let wires = r.agents.iter().filter_map(|a| a.wire.as_ref());
            let mut p50: Vec<f64> = wires.clone().filter_map(|w| w.latency_p50_us).collect();
            let mut p99: Vec<f64> = wires.filter_map(|w| w.latency_p99_us).collect();
            f.p50_us.push(median(&mut p50));
            f.p99_us.push(median(&mut p99));
            Ok(())
        })?;
    }
    Ok(())
}

/// The overload the coordinator stopped a run for, in its own words (up to its advice).
fn overload_said(stderr: &str) -> Option<String> {
    let at = stderr.find("overloaded: the swarm kept")?;
    let said = &stderr[at..];
    let end = said
        .find("; lower --speedup")
        .or_else(|| said.find('\n'))
        .unwrap_or(said.len());
    Some(said[..end].to_owned())
}

/// After an overload at `speedup`: the same run at half the rate, then a quarter and
/// an eighth, until one holds; prints each and the best rate held, so the benchmark
/// says how far real time goes at this size on this machine.
fn best_held(n: usize, config: &Path, tmp: &Path, speedup: f64) {
    for div in [2.0, 4.0, 8.0] {
        let s = speedup / div;
        let rate = 100.0 * s;
        let arg = s.to_string();
        let args = [
            "--mode",
            "realtime",
            "--speedup",
            &arg,
            "--hang-timeout-ms",
            "5000",
        ];
        match run_swarm(config, &tmp.join(format!("rt-{n}-{div}")), &args) {
            Ok((r, _, _)) => {
                let wires: Vec<_> = r.agents.iter().filter_map(|a| a.wire.as_ref()).collect();
                let ticks = (n * r.steps) as f64;
                let overruns: u64 = wires.iter().filter_map(|w| w.tick_overruns).sum();
                let mut p50: Vec<f64> = wires.iter().filter_map(|w| w.latency_p50_us).collect();
                let mut p99: Vec<f64> = wires.iter().filter_map(|w| w.latency_p99_us).collect();
                println!(
                    "  real time, best held at {n} agents: {rate:.1} ticks/s (overruns {:.2} %, sample \
                     latency p50 {:.0} µs, p99 {:.0} µs, medians over agents)",
                    100.0 * overruns as f64 / ticks,
                    median(&mut p50),
                    median(&mut p99)
                );
                return;
            }
            Err(e) => match overload_said(&e) {
                Some(said) => println!("  real time at {rate:.1} ticks/s: {said}"),
                None => {
                    println!("  real time at {rate:.1} ticks/s: the run failed: {e}");
                    return;
                }
            },
        }
    }
    println!(
        "  real time: no rate down to {:.1} ticks/s held",
        100.0 * speedup / 8.0
    );
}

/// The real-time run's figures beside its floors.
fn print_realtime(
    n: usize,
    r: &Report,
    rt: &Value,
    (private, pss): (f64, f64),
    period: Duration,
    (bare, udp): (&floor::zenoh::Realtime, &floor::udp::Udp),
) -> Result<(), String> {
    let wires: Vec<_> = r.agents.iter().filter_map(|a| a.wire.as_ref()).collect();
    let ticks = (n * r.steps) as f64;
    let overruns: u64 = wires.iter().filter_map(|w| w.tick_overruns).sum();
    let cpu: f64 = wires.iter().map(|w| w.cpu_s - w.cpu_setup_s).sum();
    let mut setup_ms: Vec<f64> = wires.iter().map(|w| 1e3 * w.cpu_setup_s).collect();
    let mut p50: Vec<f64> = wires.iter().filter_map(|w| w.latency_p50_us).collect();
    let mut p99: Vec<f64> = wires.iter().filter_map(|w| w.latency_p99_us).collect();
    let max99 = p99.iter().copied().fold(0.0, f64::max);
    let mut rss: Vec<f64> = wires.iter().map(|w| w.max_rss_kib as f64).collect();
    let (floor_us, floor_late) = floor::sleepers(n, period, r.steps as u64)?;
    let per = cpu / ticks * 1e6;
    println!(
        "  real time, {:.0} ticks/s: overruns {:.2} % (sleepers late {:.2} %); sample latency at the agents \
         p50 {:.0} µs, p99 {:.0} µs (medians over agents; worst agent p99 {max99:.0} µs); coordinator p50 {:.0} µs, p99 {:.0} µs",
        1.0 / period.as_secs_f64(),
        100.0 * overruns as f64 / ticks,
        100.0 * floor_late,
        median(&mut p50),
        median(&mut p99),
        rt["coordinator_latency_p50_us"].as_f64().unwrap_or(f64::NAN),
        rt["coordinator_latency_p99_us"].as_f64().unwrap_or(f64::NAN),
    );
    println!(
        "  agent CPU {per:.1} µs per tick (floor {floor_us:.1} µs per sleeper wake, {:.1}×; start-up apart: \
         {:.1} ms per agent); memory per agent: peak RSS {:.1} MB (binary pages shared by all), private {:.1} MB, PSS {:.1} MB",
        per / floor_us,
        median(&mut setup_ms),
        median(&mut rss) / 1024.0,
        private / 1024.0,
        pss / 1024.0
    );
    println!(
        "  real time ÷ its floor: latency p50 {:.1}×, p99 {:.1}×, CPU per tick {:.1}×",
        median(&mut p50) / bare.p50_us,
        median(&mut p99) / bare.p99_us,
        per / bare.cpu_us
    );
    println!(
        "  real time ÷ plain UDP: latency p50 {:.1}×, p99 {:.1}×, CPU per tick {:.1}×; overruns {:.2} % against {:.2} %",
        median(&mut p50) / udp.p50_us,
        median(&mut p99) / udp.p99_us,
        per / udp.cpu_us,
        100.0 * overruns as f64 / ticks,
        100.0 * udp.overruns
    );
    Ok(())
}

/// Agent CPU (start-up apart) per agent and instant, µs.
fn agent_cpu_us(r: &Report) -> f64 {
    let cpu: f64 = r
        .agents
        .iter()
        .filter_map(|a| a.wire.as_ref())
        .map(|w| w.cpu_s - w.cpu_setup_s)
        .sum();
    cpu / (r.agents.len() * r.steps) as f64 * 1e6
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if floor::child_role(&args) {
        return;
    }
    let sizes: Vec<usize> = args.iter().skip(1).filter_map(|s| s.parse().ok()).collect();
    let sizes = if sizes.is_empty() {
        vec![100, 300, 1000]
    } else {
        sizes
    };
    let tmp = std::env::temp_dir().join(format!("affine-scale-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&tmp);
    for n in sizes {
        if let Err(e) = size(n, &tmp) {
            eprintln!("n = {n}: {e}");
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
}
