//! External plants (issue 20): Case 1 nominal over agent processes whose vehicles are
//! `examples/python/plant.py` processes (the PyPI zenoh client, docs/plant.md),
//! started by `run --plant-cmd`. In lockstep every agent's events equal `simulate`'s
//! and its final state is within 1e-9 (the Python Euler step sums in the reference's
//! order); report.json's `vehicle` records the state at t = 0 the plant measured and
//! no refused measurement. In real time (the plant on its own clock) the formation
//! converges. Without a plant, the run fails naming the agent whose plant is silent.
//! A plant that sends measurements of the wrong length, with a NaN or of an instant
//! gone back, and a second plant for the same agent, are refused, counted and never
//! applied (`tests/plant_py/faulty.py`); with the router's access control
//! (`configs/acl-observers.json5`) an observer cannot speak on the plant keys and a
//! plant on nothing else; the output-based scheme (Case 2, y = Cp) runs on plants too.
//!
//! The interpreter: `$AFFINE_PYTHON`, else the virtual environment of
//! `tests/watch_py/python.rs` (the same as watch.py's).

#[allow(dead_code)]
#[path = "watch_py/python.rs"]
mod python;
#[path = "runtime_support/mod.rs"]
mod support;

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use support::*;
use wire::keys::RunKeys;

/// `--plant-cmd` for plant.py with `extra` flags.
fn plant_cmd(extra: &str) -> String {
    let script = repo().join("examples").join("python").join("plant.py");
    script_cmd(&script, "", extra)
}

/// `--plant-cmd` for the Python `script` with `before` ahead of plant.py's
/// arguments and `extra` after them.
fn script_cmd(script: &Path, before: &str, extra: &str) -> String {
    let py = python::interpreter();
    format!(
        "'{}' '{}' {before} {{endpoint}} {{run}} {{agent}} {{config}} {{initial}} {extra}",
        py.display(),
        script.display()
    )
}

/// Every agent of `run` has `simulate`'s events and final state (within 1e-9).
fn same_as_simulate(sim: &report::Report, run: &report::Report) {
    let finals: Vec<Vec<f64>> = sim.agents.iter().map(|a| a.final_state.clone()).collect();
    same_events_and_finals(sim, run, &finals);
}

/// Every agent of `run` has `simulate`'s events, and its final state is within 1e-9
/// of `finals` (per agent, in order).
fn same_events_and_finals(sim: &report::Report, run: &report::Report, finals: &[Vec<f64>]) {
    assert_eq!(run.mode, "lockstep");
    assert_eq!(sim.agents.len(), run.agents.len());
    for ((x, y), want) in sim.agents.iter().zip(&run.agents).zip(finals) {
        assert_eq!(x.events, y.events, "agent {}", x.id);
        assert_eq!(want.len(), y.final_state.len(), "agent {}", x.id);
        for (p, q) in want.iter().zip(&y.final_state) {
            assert!((p - q).abs() <= 1e-9, "agent {}: {p} vs {q}", x.id);
        }
    }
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

/// Every agent's `var` (`p`: state, `z`: observer's estimate) in row k = 0
/// (`last`: the last row) of the reference's `trace.csv` in `dir`.
fn trace_states(dir: &Path, n: usize, var: &str, last: bool) -> Vec<Vec<f64>> {
    let text = read(&dir.join("trace.csv"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let line = if last { lines.last() } else { lines.next() };
    let row: Vec<&str> = line.expect("a row").split(',').collect();
    (1..=n)
        .map(|id| {
            (0..)
                .map_while(|i| {
                    let col = header
                        .iter()
                        .position(|h| *h == format!("a{id}.{var}{i}"))?;
                    row[col].parse::<f64>().ok()
                })
                .collect()
        })
        .collect()
}

/// `simulate` and a lockstep `run` of `name`'s nominal scenario, `seconds` long, on
/// the plants of `cmd`: (the directory both live in, simulate's report, the run's).
fn lockstep_beside_simulate(
    name: &str,
    seconds: f64,
    cmd: &str,
) -> (tempfile::TempDir, report::Report, report::Report) {
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = with_duration(name, seconds, tmp.path());
    let (sim, run) = (tmp.path().join("sim"), tmp.path().join("run"));
    simulate(&cfg, "nominal", &sim);
    let cfg_s = cfg.to_string_lossy().into_owned();
    let f = run_ok(
        &["run", &cfg_s, "--scenario", "nominal", "--plant-cmd", cmd],
        &run,
        Duration::from_secs(180),
    );
    eprintln!(
        "{name} nominal, {seconds} s, lockstep on Python plants: {:?}",
        f.elapsed
    );
    let (a, b) = (report(&sim, "nominal"), report(&run, "nominal"));
    (tmp, a, b)
}

#[test]
fn lockstep_on_python_plants_equals_simulate() {
    let _serial = serial();
    let (tmp, a, b) = lockstep_beside_simulate("case1-state.toml", 3.0, &plant_cmd(""));
    let sim = tmp.path().join("sim");
    same_as_simulate(&a, &b);
    let initial = trace_states(&sim.join("nominal"), a.agents.len(), "p", false);
    for (x, y) in a.agents.iter().zip(&b.agents) {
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

#[test]
fn refused_measurements_are_counted_and_never_applied() {
    let _serial = serial();
    // Agent 3's plant misbehaves, and a second plant speaks for it.
    let faulty = repo().join("tests").join("plant_py").join("faulty.py");
    let cmd = script_cmd(&faulty, "3", "");
    let (_tmp, a, b) = lockstep_beside_simulate("case1-state.toml", 3.0, &cmd);
    // Nothing refused was applied: the very events and states of simulate.
    same_as_simulate(&a, &b);
    let n = 300.0;
    for y in &b.agents {
        assert_eq!(vehicle(y, "measurements"), n + 1.0, "agent {}", y.id);
        let got = (vehicle(y, "plant_malformed"), vehicle(y, "plant_backwards"));
        let foreign = vehicle(y, "plant_foreign");
        if y.id == 3 {
            // Wrong length and NaN at k = 1..=N, instant 0 at k = 2..=N, all from the
            // plant's own session (in order); the second plant's y_k + 100 at
            // k = 1..=N, on a link of its own: its last may come after the agent is done.
            assert_eq!(got, (2.0 * n, n - 1.0), "agent 3");
            assert!((n - 1.0..=n).contains(&foreign), "agent 3: {foreign}");
        } else {
            assert_eq!((got.0, got.1, foreign), (0.0, 0.0, 0.0), "agent {}", y.id);
        }
    }
}

#[test]
fn output_based_lockstep_on_python_plants_equals_simulate() {
    let _serial = serial();
    let (tmp, a, b) = lockstep_beside_simulate("case2-output.toml", 2.0, &plant_cmd(""));
    let sim = tmp.path().join("sim");
    // An agent on an external plant knows its vehicle only through y = Cp: its final
    // state is its observer's estimate z, which simulate's trace holds beside p.
    let estimates = trace_states(&sim.join("nominal"), a.agents.len(), "z", true);
    same_events_and_finals(&a, &b, &estimates);
    for y in &b.agents {
        assert_eq!(vehicle(y, "measurements"), 201.0, "agent {}", y.id);
        no_refusals(y);
    }
}

/// Forgeries on the plant keys and by a plant, until `stop`: as `observer`, a
/// well-formed measurement (length `len`) on every agent's measurement key; as
/// `plant`, a sample on every agent's sample key and a Stop on the control key.
/// Counts the rounds in `rounds`.
fn forge_on_plant_keys(
    endpoint: &str,
    run_id: &str,
    (n, len): (usize, usize),
    (observer, plant): (&net::Credentials, &net::Credentials),
    rounds: &AtomicU64,
    stop: &AtomicBool,
) {
    let rt = net::runtime(1).expect("runtime");
    rt.block_on(async {
        let keys = RunKeys::new(run_id).expect("run id");
        let open = |creds| async move {
            let config = net::client_config_with(endpoint, 5000, Some(creds)).expect("config");
            net::open(config).await.expect("a known user may join")
        };
        let (watcher, vehicle) = (open(observer).await, open(plant).await);
        let mut measurements = Vec::new();
        let mut samples = Vec::new();
        for id in 1..=n {
            let m = net::declare_publisher(&watcher, keys.plant_measurement(id));
            measurements.push(m.await.expect("pub"));
            let s = net::declare_publisher(&vehicle, keys.sample(id));
            samples.push(s.await.expect("pub"));
        }
        let control = net::declare_publisher(&vehicle, keys.control())
            .await
            .expect("pub");
        let mut k = 0u64;
        while !stop.load(Ordering::Relaxed) {
            for (i, (m, s)) in measurements.iter().zip(&samples).enumerate() {
                let y = wire::plant::encode_plant(k, &vec![99.0; len]);
                m.put(y)
                    .source_info(net::source_info(m, 0))
                    .await
                    .expect("put");
                let forged = wire::SampleMsg {
                    agent: (i + 1) as u32,
                    instant: k,
                    initial: false,
                    events: 1_000_000 + k,
                    sent_unix_ns: net::unix_ns(),
                    state: vec![9.0; len],
                    comp: vec![9.0; len],
                };
                s.put(wire::encode(&forged)).await.expect("put");
            }
            let stop_msg = wire::encode(&wire::Control::Stop);
            control.put(stop_msg).await.expect("put");
            k += 1;
            rounds.store(k, Ordering::Relaxed);
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        let _ = watcher.close().await;
        let _ = vehicle.close().await;
    });
}

#[test]
fn plant_keys_obey_the_access_control() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let (auth, plant_auth) = (tmp.path().join("swarm.auth"), tmp.path().join("plant.auth"));
    let users = "swarm:Sw4rm-pass\nobserver:0bserver-pass\nplant:Pl4nt-pass\n";
    std::fs::write(&auth, users).expect("auth file");
    std::fs::write(&plant_auth, "plant:Pl4nt-pass\n").expect("plant auth file");
    let creds = |user: &str, password: &str| net::Credentials {
        user: user.into(),
        password: password.into(),
    };
    let (observer, plant) = (
        creds("observer", "0bserver-pass"),
        creds("plant", "Pl4nt-pass"),
    );
    let cfg = with_duration("case1-state.toml", 10.0, tmp.path());
    let (sim, run) = (tmp.path().join("sim"), tmp.path().join("run"));
    simulate(&cfg, "nominal", &sim);
    let s = |p: &Path| p.to_string_lossy().into_owned();
    let acl = repo().join("configs").join("acl-observers.json5");
    // The plants log in as `plant`, which may speak on the plant keys only.
    let cmd = plant_cmd(&format!("--auth-file '{}'", plant_auth.display()));
    let (cfg_s, auth_s, acl_s) = (s(&cfg), s(&auth), s(&acl));
    let args = [
        "run",
        &cfg_s,
        "--scenario",
        "nominal",
        "--plant-cmd",
        &cmd,
        "--auth-file",
        &auth_s,
        "--acl-file",
        &acl_s,
    ];
    let mut c = Coordinator::start(&args, &run);
    let info = c.wait_state("running", Duration::from_secs(60));
    let endpoint = info["endpoint"].as_str().expect("endpoint").to_owned();
    let run_id = info["run_id"].as_str().expect("run id").to_owned();
    let (rounds, stop) = (AtomicU64::new(0), AtomicBool::new(false));
    std::thread::scope(|scope| {
        let forger = scope.spawn(|| {
            let who = (&observer, &plant);
            forge_on_plant_keys(&endpoint, &run_id, (10, 3), who, &rounds, &stop)
        });
        let deadline = Instant::now() + Duration::from_secs(30);
        while rounds.load(Ordering::Relaxed) < 20 && !forger.is_finished() {
            assert!(Instant::now() < deadline, "the forger never got going");
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(
            read(&run.join("run.json")).contains("\"running\""),
            "the run ended before the forgeries: make it longer"
        );
        let f = c.wait(Duration::from_secs(180));
        stop.store(true, Ordering::Relaxed);
        forger.join().expect("the forger");
        assert!(f.status.success(), "the run failed:\n{}", f.stderr);
    });
    let (a, b) = (report(&sim, "nominal"), report(&run, "nominal"));
    same_as_simulate(&a, &b);
    for y in &b.agents {
        no_refusals(y);
        let w = y.wire.as_ref().expect("wire figures");
        assert_eq!(w.events_counted, w.events_reported, "agent {}", y.id);
        let heard = (w.foreign_samples, w.stale_samples, w.foreign_controls);
        assert_eq!(heard, (0, 0, 0), "agent {} heard a forgery", y.id);
    }
}
