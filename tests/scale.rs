//! A swarm of 200 agent processes on loopback (issue 7), at a size CI can afford: a
//! formation written by `coordinator generate` (planar Delaunay graph, double
//! integrators, local stress), then
//!
//! - lockstep: every agent ready, every event counted on the wire equal to the
//!   agent's own count, and the run equal to `simulate` to the bit (events and final
//!   states), agents never having read the scenario file;
//! - real time: it runs to the end with exact counts, and every agent reports its own
//!   CPU time and peak memory.
//!
//! The binary the agents exec is checked to be linked without PIE (its start-up).
//!
//! The 1,000-agent figures come from `cargo bench -p coordinator --bench scale`,
//! not from timed tests.

mod runtime_support;

use std::time::Duration;

use report::Report;
use runtime_support::*;

const N: usize = 200;

fn assert_counts_exact(r: &Report) {
    assert_eq!(r.agents.len(), N);
    for a in &r.agents {
        let w = a.wire.as_ref().expect("wire figures");
        assert_eq!(
            w.events_counted, w.events_reported,
            "agent {}: events on the wire vs reported",
            a.id
        );
        assert!(w.cpu_s > 0.0, "agent {} reports no CPU time", a.id);
        assert!(w.max_rss_kib > 0, "agent {} reports no memory", a.id);
    }
    let total: u64 = r.agents.iter().map(|a| a.events).sum();
    assert!(total > 0, "nobody triggered");
}

#[test]
fn two_hundred_agents_in_lockstep_equal_simulate() {
    let _guard = serial();
    let tmp = tempfile::tempdir().unwrap();
    let config = generate(tmp.path(), N, 3, 1.5);
    let sim = tmp.path().join("sim");
    simulate(&config, "nominal", &sim);
    let run = tmp.path().join("run");
    run_ok(
        &[
            "run",
            config.to_str().unwrap(),
            "--scenario",
            "nominal",
            "--quiet",
        ],
        &run,
        Duration::from_secs(240),
    );
    let a = report(&sim, "nominal");
    let b = report(&run, "nominal");
    assert_counts_exact(&b);
    assert_eq!(a.steps, b.steps);
    for (x, y) in a.agents.iter().zip(&b.agents) {
        assert_eq!(x.events, y.events, "agent {} event count", x.id);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&x.final_state),
            bits(&y.final_state),
            "agent {} final state",
            x.id
        );
    }
    let runtime: serde_json::Value =
        serde_json::from_str(&read(&run.join("nominal").join("runtime.json"))).unwrap();
    let spawn_ms = runtime["spawn_ms"].as_f64().unwrap();
    assert!(spawn_ms > 0.0 && spawn_ms <= runtime["ready_ms"].as_f64().unwrap());
    // Traces of 200 agents are merged into one trace.csv.
    assert!(run.join("nominal").join("trace.csv").exists());
}

#[test]
fn two_hundred_agents_in_real_time() {
    let _guard = serial();
    let tmp = tempfile::tempdir().unwrap();
    let config = generate(tmp.path(), N, 3, 1.5);
    let run = tmp.path().join("run");
    run_ok(
        &[
            "run",
            config.to_str().unwrap(),
            "--scenario",
            "nominal",
            "--mode",
            "realtime",
            // 25 ticks/s: 200 agents at 50 ticks/s were at the edge of these two
            // cores (an agent silent for 1 s once in a full suite run, 2026-12-17).
            "--speedup",
            "0.25",
            "--trace-every",
            "5",
            "--quiet",
        ],
        &run,
        Duration::from_secs(240),
    );
    let r = report(&run, "nominal");
    assert_eq!(r.mode, "realtime");
    assert_counts_exact(&r);
    for a in &r.agents {
        let w = a.wire.as_ref().unwrap();
        assert!(w.tick_overruns.is_some(), "agent {}", a.id);
    }
    // --trace-every 5: rows at k = 0, 5, 10, … and the final state.
    let trace = read(&run.join("nominal").join("trace").join("agent-7.csv"));
    let ks: Vec<u64> = trace
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').next()?.parse().ok())
        .collect();
    assert_eq!(&ks[..3], &[0, 5, 10], "{trace}");
    assert_eq!(*ks.last().unwrap(), r.steps as u64);
}

/// The binary every agent process execs is linked without PIE (`coordinator/build.rs`):
/// no dynamic relocations for each of a thousand agents to apply at start-up.
#[test]
#[cfg(target_os = "linux")]
fn the_agents_binary_is_not_position_independent() {
    const ET_EXEC: u16 = 2;
    let elf = std::fs::read(bin()).expect("reading the coordinator binary");
    assert_eq!(&elf[..4], b"\x7fELF", "not an ELF file");
    let e_type = u16::from_le_bytes([elf[16], elf[17]]);
    assert_eq!(
        e_type, ET_EXEC,
        "e_type {e_type}: a PIE (3) or other, not an executable"
    );
}
