//! External plants (issue 20): Case 1 nominal over agent processes whose vehicles are
//! `examples/python/plant.py` processes (the PyPI zenoh client, docs/plant.md),
//! started by `run --plant-cmd`. In lockstep every agent's events equal `simulate`'s
//! and its final state is within 1e-9 (the Python Euler step sums in the reference's
//! order); report.json's `vehicle` records the state at t = 0 the plant measured and
//! no refused measurement. In real time (the plant on its own clock) the formation
//! converges. Without a plant, the run fails naming the agent whose plant is silent.
//!
//! The interpreter: `$AFFINE_PYTHON`, else the virtual environment of
//! `tests/watch_py/python.rs` (the same as watch.py's).

#[allow(dead_code)]
#[path = "watch_py/python.rs"]
mod python;
#[path = "runtime_support/mod.rs"]
mod support;

use std::path::Path;
use std::time::Duration;

use support::*;

/// `--plant-cmd` for plant.py with `extra` flags.
fn plant_cmd(extra: &str) -> String {
    let py = python::interpreter();
    let script = repo().join("examples").join("python").join("plant.py");
    format!(
        "'{}' '{}' {{endpoint}} {{run}} {{agent}} {{config}} {{initial}} {extra}",
        py.display(),
        script.display()
    )
}

fn vehicle(a: &report::AgentReport, name: &str) -> f64 {
    a.figure(name)
        .unwrap_or_else(|| panic!("agent {}: no vehicle.{name}", a.id))
}

fn no_refusals(a: &report::AgentReport) {
    for n in ["plant_malformed", "plant_foreign", "plant_backwards"] {
        assert_eq!(vehicle(a, n), 0.0, "agent {}: {n}", a.id);
    }
}

/// Every agent's p(0) from row k = 0 of the reference's `trace.csv` in `dir`.
fn initial_states(dir: &Path, n: usize) -> Vec<Vec<f64>> {
    let text = read(&dir.join("trace.csv"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let row: Vec<&str> = lines.next().expect("row 0").split(',').collect();
    (1..=n)
        .map(|id| {
            (0..)
                .map_while(|i| {
                    let col = header.iter().position(|h| *h == format!("a{id}.p{i}"))?;
                    row[col].parse::<f64>().ok()
                })
                .collect()
        })
        .collect()
}

#[test]
fn lockstep_on_python_plants_equals_simulate() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = with_duration("case1-state.toml", 3.0, tmp.path());
    let (sim, run) = (tmp.path().join("sim"), tmp.path().join("run"));
    simulate(&cfg, "nominal", &sim);
    let cfg_s = cfg.to_string_lossy().into_owned();
    let cmd = plant_cmd("");
    let f = run_ok(
        &["run", &cfg_s, "--scenario", "nominal", "--plant-cmd", &cmd],
        &run,
        Duration::from_secs(180),
    );
    let (a, b) = (report(&sim, "nominal"), report(&run, "nominal"));
    assert_eq!(b.mode, "lockstep");
    let initial = initial_states(&sim.join("nominal"), a.agents.len());
    for (x, y) in a.agents.iter().zip(&b.agents) {
        assert_eq!(x.events, y.events, "agent {}", x.id);
        for (p, q) in x.final_state.iter().zip(&y.final_state) {
            assert!((p - q).abs() <= 1e-9, "agent {}: {p} vs {q}", x.id);
        }
        assert_eq!(initial[x.id - 1].len(), 3, "agent {}", x.id);
        for (i, v) in initial[x.id - 1].iter().enumerate() {
            // report.json holds the exact value; serde_json's default float parser
            // may read it back one ulp off.
            let got = vehicle(y, &format!("initial_{i}"));
            assert!(
                (got - v).abs() <= 1e-15 * v.abs().max(1.0),
                "agent {}: {got} vs {v}",
                x.id
            );
        }
        assert_eq!(vehicle(y, "measurements"), 301.0, "agent {}", x.id);
        no_refusals(y);
    }
    eprintln!(
        "case 1 nominal, 3 s, lockstep on Python plants: {:?}",
        f.elapsed
    );
}

#[test]
fn realtime_on_python_plants_converges() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = with_duration("case1-state.toml", 8.0, tmp.path());
    let sim = tmp.path().join("sim");
    simulate(&cfg, "nominal", &sim);
    let cfg_s = cfg.to_string_lossy().into_owned();
    let cmd = plant_cmd("--clock 2");
    let run = tmp.path().join("run");
    run_ok(
        &[
            "run",
            &cfg_s,
            "--scenario",
            "nominal",
            "--mode",
            "realtime",
            "--speedup",
            "2",
            "--hang-timeout-ms",
            "3000",
            "--plant-cmd",
            &cmd,
        ],
        &run,
        Duration::from_secs(180),
    );
    let (a, b) = (report(&sim, "nominal"), report(&run, "nominal"));
    assert_eq!(b.mode, "realtime");
    eprintln!(
        "real time on Python plants: leaders {:.3e} (simulate {:.3e}), followers {:.3e} ({:.3e})",
        b.final_leader_error, a.final_leader_error, b.final_follower_error, a.final_follower_error
    );
    assert!(b.final_leader_error < 0.1, "{}", b.final_leader_error);
    assert!(b.final_follower_error < 0.1, "{}", b.final_follower_error);
    for y in &b.agents {
        no_refusals(y);
        assert!(vehicle(y, "measurements") > 100.0, "agent {}", y.id);
    }
}

#[test]
fn a_silent_plant_fails_the_run_naming_the_agent() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let text = read(&config("case1-state.toml")) + "\n[plant]\nmodel = \"external\"\n";
    let cfg = tmp.path().join("external.toml");
    std::fs::write(&cfg, text).expect("writing the config");
    let cfg_s = cfg.to_string_lossy().into_owned();
    let mut c = Coordinator::start(
        &[
            "run",
            &cfg_s,
            "--scenario",
            "nominal",
            "--plants-timeout-ms",
            "1500",
            "--ready-timeout-ms",
            "20000",
        ],
        &tmp.path().join("run"),
    );
    let f = c.wait(Duration::from_secs(60));
    assert!(!f.status.success());
    assert!(
        f.stderr.contains("plant: no first measurement"),
        "stderr:\n{}",
        f.stderr
    );
    assert!(f.stderr.contains("agent "), "{}", f.stderr);
    // simulate refuses it, saying why.
    let out = std::process::Command::new(bin())
        .args(["simulate", &cfg_s, "--quiet", "--out"])
        .arg(tmp.path().join("sim"))
        .output()
        .expect("simulate");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("external"));
}
