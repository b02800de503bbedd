//! The channel model over real processes (issue 8, item 1): loss, delay and jitter
//! applied where samples are received.
//!
//! - a lossy, delayed lockstep run equals a lossy, delayed `simulate` to the bit
//!   (events, states, traces, and what every link delivered, dropped and delayed),
//!   from the scenario's `[network]` section and from the command-line flags;
//! - the model really acts: the lossy run differs from the perfect one and loses
//!   about the share of samples asked for;
//! - a real-time run with loss and delay in ms converges within stated bounds.

mod runtime_support;

use std::path::{Path, PathBuf};
use std::time::Duration;

use report::Report;
use runtime_support::*;

fn bits(xs: &[f64]) -> Vec<u64> {
    xs.iter().map(|x| x.to_bits()).collect()
}

/// Case 1 with a `[network]` section: 10 % loss, delay 1 + 0..=2 instants, and the
/// links into agent 5 losing half their samples.
fn lossy_case1(dir: &Path) -> PathBuf {
    let mut text = std::fs::read_to_string(config("case1-state.toml")).expect("case 1");
    text.push_str(
        "\n[network]\nseed = 5\nloss = 0.1\ndelay = 1\njitter = 2\n\n\
         [[network.link]]\nto = 5\nloss = 0.5\n",
    );
    let path = dir.join("case1-lossy.toml");
    std::fs::write(&path, text).expect("writing the lossy config");
    path
}

/// The lockstep report equals the reference, the channel's counts included.
fn assert_equal(sim: &Report, run: &Report, sim_dir: &Path, run_dir: &Path) {
    assert_eq!(run.mode, "lockstep");
    assert_eq!(sim.network, run.network);
    assert!(sim.network.is_some(), "the report records the model");
    for (x, y) in sim.agents.iter().zip(&run.agents) {
        assert_eq!(x.events, y.events, "agent {} events", x.id);
        assert_eq!(bits(&x.final_state), bits(&y.final_state), "agent {}", x.id);
        assert_eq!(x.network, y.network, "agent {}: what its links did", x.id);
        let w = y.wire.as_ref().expect("wire figures");
        assert_eq!(w.events_counted, w.events_reported, "agent {}", x.id);
    }
    for file in ["events.csv", "trace.csv"] {
        let (p, q) = (
            sim_dir.join(&sim.scenario).join(file),
            run_dir.join(&run.scenario).join(file),
        );
        assert!(
            read(&p) == read(&q) && !read(&p).is_empty(),
            "{file} differs between {} and {}",
            p.display(),
            q.display()
        );
    }
}

#[test]
fn lossy_lockstep_equals_lossy_simulate() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = lossy_case1(tmp.path());
    let cfg_s = cfg.to_string_lossy().into_owned();
    let (sim, run, perfect) = (
        tmp.path().join("sim"),
        tmp.path().join("run"),
        tmp.path().join("perfect"),
    );
    simulate_with(&cfg, "nominal", &sim, &[]);
    run_ok(
        &["run", &cfg_s, "--scenario", "nominal"],
        &run,
        Duration::from_secs(60),
    );
    let (a, b) = (report(&sim, "nominal"), report(&run, "nominal"));
    assert_equal(&a, &b, &sim, &run);

    // The model acts: about 10 % lost on ordinary links, about half into agent 5.
    let share = |r: &Report, pick: &dyn Fn(usize) -> bool| {
        let (mut lost, mut all) = (0u64, 0u64);
        for ag in &r.agents {
            for l in &ag.network.as_ref().expect("network figures").links {
                if pick(ag.id) {
                    lost += l.dropped;
                    all += l.delivered + l.dropped + l.superseded + l.in_flight;
                }
            }
        }
        lost as f64 / all as f64
    };
    let ordinary = share(&a, &|id| id != 5);
    let into5 = share(&a, &|id| id == 5);
    assert!((0.05..0.15).contains(&ordinary), "loss {ordinary}");
    assert!((0.4..0.6).contains(&into5), "loss into agent 5: {into5}");
    assert!(a
        .agents
        .iter()
        .any(|g| g.network.as_ref().unwrap().delayed > 0));
    simulate(&config("case1-state.toml"), "nominal", &perfect);
    let p = report(&perfect, "nominal");
    assert!(p.network.is_none(), "no model, no network figures");
    assert_ne!(
        bits(&p.agents[4].final_state),
        bits(&a.agents[4].final_state),
        "loss changes the run"
    );
}

#[test]
fn command_line_flags_set_the_model_in_every_mode() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = config("case2-output.toml");
    let cfg_s = cfg.to_string_lossy().into_owned();
    let flags = ["--loss", "0.05", "--delay", "2", "--net-seed", "9"];
    let (sim, run) = (tmp.path().join("sim"), tmp.path().join("run"));
    simulate_with(&cfg, "rotation", &sim, &flags);
    let mut args = vec!["run", cfg_s.as_str(), "--scenario", "rotation"];
    args.extend(flags);
    run_ok(&args, &run, Duration::from_secs(60));
    let (a, b) = (report(&sim, "rotation"), report(&run, "rotation"));
    assert_equal(&a, &b, &sim, &run);
    let net = a.network.as_ref().expect("model");
    assert_eq!((net.seed, net.base.loss, net.base.delay), (9, 0.05, 2));

    // An out-of-range flag is an error naming it, before anything runs.
    let out = std::process::Command::new(bin())
        .args(["simulate", &cfg_s, "--loss", "1.5", "--out"])
        .arg(tmp.path().join("bad"))
        .output()
        .expect("running simulate");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("--loss") && err.contains("1.5"), "{err}");
}

#[test]
fn realtime_with_loss_and_delay_converges() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg_s = config("case1-state.toml").to_string_lossy().into_owned();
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
            "4",
            "--loss",
            "0.05",
            "--delay-ms",
            "10",
            "--jitter-ms",
            "5",
        ],
        &run,
        Duration::from_secs(60),
    );
    let r = report(&run, "nominal");
    // Stated bounds: the perfect network ends at about 1e-3 / 3e-3 and 20 % loss with
    // 2–4 instants of delay in simulate at about 1e-3 / 8e-3; 5 % loss and 10–15 ms
    // (4–6 ticks at ×4) must stay within 1e-2 / 5e-2 of the targets (from ~9).
    assert!(
        r.final_leader_error < 1e-2 && r.final_follower_error < 5e-2,
        "errors {} / {}",
        r.final_leader_error,
        r.final_follower_error
    );
    let (mut lost, mut all, mut delayed) = (0u64, 0u64, 0u64);
    for a in &r.agents {
        let n = a.network.as_ref().expect("network figures");
        lost += n.dropped;
        delayed += n.delayed;
        all += n.delivered + n.dropped + n.superseded + n.in_flight;
        let w = a.wire.as_ref().expect("wire figures");
        assert_eq!(w.events_counted, w.events_reported, "agent {}", a.id);
    }
    let share = lost as f64 / all as f64;
    assert!((0.02..0.09).contains(&share), "lost {share}");
    assert_eq!(delayed, all - lost, "every kept sample was delayed");
}
