//! `cargo bench --workspace --bench chaos`: long chaos runs (issue 22, item 2) —
//! 10 minutes each (`CHAOS_SECONDS` to change it) of Case 1 nominal and of a
//! 100-agent generated swarm, under `kill=2/min,stop=2/min,hang=1/min` (seed 7,
//! hang timeout 3 s), in real time with restarts: Case 1 at 1×, the 100-agent swarm
//! at 0.25× (25 ticks/s). At its steady state that formation triggers on about 30 %
//! of its agents' ticks (`simulate`: ~2970 events/s at 1×, each delivered to ~11
//! neighbours and the coordinator), which two cores cannot carry at 1× or 0.5×
//! (the coordinator's message lag grows past a second within 20 s, faults or not);
//! at 0.25× it is ~750 samples/s, what the scale bench's swarms carry.
//!
//! Prints per swarm: faults per minute by kind; detection p50 / p99 of kills (the
//! child reaper) and of hangs (with the hang timeout itself as their floor); rejoin
//! p50 / p99 (death noticed → `Resume` sent); events counted on the wire vs reported
//! by the agents (nothing lost: equal); the memory series (the coordinator's, and
//! the largest growth of an agent incarnation between its thirds' medians); the
//! checks that failed, if any. Not a test:
//! nothing is asserted (the run's own checks are reported).

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use serde_json::Value;

const FAULTS: &str = "kill=2/min,stop=2/min,hang=1/min";
const HANG_MS: u64 = 3000;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_coordinator")
}

/// p50 and p99 (nearest rank) of `xs`, ms, as text.
fn p50_p99(mut xs: Vec<f64>) -> String {
    if xs.is_empty() {
        return "-".to_owned();
    }
    xs.sort_by(f64::total_cmp);
    let at = |q: f64| xs[((q * (xs.len() - 1) as f64).round() as usize).min(xs.len() - 1)];
    let p99 = at(0.99);
    let n = xs.len();
    format!(
        "p50 {:.0} ms, p99 {p99:.0} ms (n = {n})",
        support::median(&mut xs)
    )
}

fn of_kind<'a>(faults: &'a [Value], kind: &'a str) -> impl Iterator<Item = &'a Value> + 'a {
    faults
        .iter()
        .filter(move |f| f["kind"] == kind && !f["injected_s"].is_null())
}

fn ms_between(f: &Value, from: &str, to: &str) -> Option<f64> {
    Some((f[to].as_f64()? - f[from].as_f64()?) * 1e3)
}

fn chaos(
    name: &str,
    config: &Path,
    scenario: Option<&str>,
    (seconds, speedup): (u64, f64),
    out: &Path,
) {
    let mut cmd = Command::new(bin());
    cmd.arg("chaos").arg(config);
    cmd.args(["--speedup", &speedup.to_string()]);
    if let Some(s) = scenario {
        cmd.args(["--scenario", s]);
    }
    let t = Instant::now();
    let status = cmd
        .args(["--seconds", &seconds.to_string(), "--seed", "7"])
        .args([
            "--faults",
            FAULTS,
            "--hang-timeout-ms",
            &HANG_MS.to_string(),
        ])
        .args(["--quiet", "--out"])
        .arg(out)
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(out.with_extension("stderr.txt")).expect("stderr file"))
        .status();
    let wall = t.elapsed().as_secs_f64();
    let c = match support::json(&out.join("chaos.json")) {
        Ok(c) => c,
        Err(e) => {
            println!("{name}: no chaos.json ({e}); exit {status:?}");
            return;
        }
    };
    let faults = c["faults"].as_array().cloned().unwrap_or_default();
    let minutes = seconds as f64 / 60.0;
    let rate = |k: &str| of_kind(&faults, k).count() as f64 / minutes;
    let kill_detect: Vec<f64> = of_kind(&faults, "kill")
        .filter_map(|f| ms_between(f, "injected_s", "detected_s"))
        .collect();
    let hang_detect: Vec<f64> = of_kind(&faults, "hang")
        .filter_map(|f| ms_between(f, "injected_s", "detected_s"))
        .collect();
    let rejoin: Vec<f64> = faults
        .iter()
        .filter(|f| !f["restarted_pid"].is_null())
        .filter_map(|f| ms_between(f, "detected_s", "back_s"))
        .collect();
    let t = &c["totals"];
    let (counted, reported) = (
        t["events_counted"].as_u64().unwrap_or(0),
        t["events_reported"].as_u64().unwrap_or(0),
    );
    // Agent by agent, over all lives, from the run's own report.
    let apart: Vec<String> = c["scenario"]
        .as_str()
        .and_then(|s| support::report(&out.join(s).join("report.json")).ok())
        .map(|r| {
            r.agents
                .iter()
                .filter_map(|a| a.wire.as_ref().map(|w| (a.id, w)))
                .filter(|(_, w)| w.events_counted != w.events_reported)
                .map(|(id, w)| format!("agent {id}: {} vs {}", w.events_counted, w.events_reported))
                .collect()
        })
        .unwrap_or_else(|| vec!["no report.json".to_owned()]);
    let failed: Vec<String> = c["checks"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|k| k["ok"] != true)
        .map(|k| format!("{}: {}", k["name"], k["detail"]))
        .collect();
    println!(
        "{name} ({} agents, {seconds} s at {speedup}×, wall {wall:.0} s): {:.1} faults/min \
         (kill {:.1}, stop {:.1}, hang {:.1}); {} restarts",
        c["agents"],
        t["faults_per_minute"].as_f64().unwrap_or(0.0),
        rate("kill"),
        rate("stop"),
        rate("hang"),
        t["restarts"]
    );
    println!("  kill detection {}", p50_p99(kill_detect));
    println!(
        "  hang detection {} (floor: the hang timeout, {HANG_MS} ms)",
        p50_p99(hang_detect)
    );
    println!("  rejoin {}", p50_p99(rejoin));
    println!(
        "  events: {counted} counted on the wire, {reported} reported ({}); memory {} → {} KiB",
        if counted == reported && apart.is_empty() {
            "nothing lost".to_owned()
        } else if !apart.is_empty() {
            apart.join(", ")
        } else {
            format!("{} apart", counted.abs_diff(reported))
        },
        c["memory"]["rss_start_kib"],
        c["memory"]["rss_end_kib"]
    );
    let series = &c["memory"]["series"];
    let co = &series["coordinator"];
    // The largest growth of an agent incarnation between its thirds' medians.
    let agent_growth = series["agents"]
        .as_array()
        .into_iter()
        .flatten()
        .flat_map(|a| a["lives"].as_array().cloned().unwrap_or_default())
        .filter_map(|l| {
            Some(l["last_third_median_kib"].as_i64()? - l["second_third_median_kib"].as_i64()?)
        })
        .max();
    println!(
        "  memory series: coordinator {} → {} KiB (peak {}), medians {} → {}; the most an \
         agent incarnation grew between its thirds: {} KiB",
        co["first_kib"],
        co["last_kib"],
        co["peak_kib"],
        co["second_third_median_kib"],
        co["last_third_median_kib"],
        agent_growth.map_or("-".to_owned(), |g| g.to_string())
    );
    if failed.is_empty() {
        println!("  every check passed");
    } else {
        println!("  FAILED: {}", failed.join("; "));
    }
}

fn main() {
    let seconds: u64 = std::env::var("CHAOS_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(600);
    let tmp = tempfile::tempdir().expect("tempdir");
    let case1 = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/case1-state.toml");
    chaos(
        "Case 1",
        &case1,
        Some("nominal"),
        (seconds, 1.0),
        &tmp.path().join("case1"),
    );
    let generated = tmp.path().join("gen100.toml");
    match support::generate(Command::new(bin()), 100, &[], &generated) {
        Ok(_) => chaos(
            "generated",
            &generated,
            None,
            (seconds, 0.25),
            &tmp.path().join("gen100"),
        ),
        Err(e) => println!("generated: {e}"),
    }
}
