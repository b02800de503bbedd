//! Every triggering rule over real agent processes (issue 9): for each rule, the
//! lockstep run (`coordinator run --trigger RULE`) equals `coordinator simulate
//! --trigger RULE` to the bit (events, instants, final states, adaptive parameters,
//! events.csv, trace.csv), on both cases, and the rule is the one in the report.
//! The rule reaches each agent in its slice; no agent reads the scenario file.
//!
//! Short runs (2 s of model time), one swarm at a time (`runtime_support::serial`).

mod runtime_support;

use std::path::Path;
use std::time::Duration;

use runtime_support::*;

fn bits(xs: &[f64]) -> Vec<u64> {
    xs.iter().map(|x| x.to_bits()).collect()
}

fn assert_same(sim: &Path, run: &Path, what: &str) {
    let (a, b) = (report(sim, "nominal"), report(run, "nominal"));
    assert_eq!(b.mode, "lockstep", "{what}");
    assert_eq!(a.rule, b.rule, "{what}");
    for (x, y) in a.agents.iter().zip(&b.agents) {
        assert_eq!(x.events, y.events, "{what}: agent {} events", x.id);
        assert_eq!(
            bits(&x.final_state),
            bits(&y.final_state),
            "{what}: agent {}",
            x.id
        );
        assert_eq!(x.adaptive, y.adaptive, "{what}: agent {} adaptive", x.id);
        let w = y.wire.as_ref().expect("wire figures");
        assert_eq!(
            w.events_counted, y.events,
            "{what}: agent {} on the wire",
            x.id
        );
    }
    for file in ["events.csv", "trace.csv"] {
        let (p, q) = (
            sim.join("nominal").join(file),
            run.join("nominal").join(file),
        );
        assert!(
            read(&p) == read(&q) && !read(&p).is_empty(),
            "{what}: {file} differs"
        );
    }
}

fn every_rule_lockstep_equals_simulate(case: &str) {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = with_duration(case, 2.0, tmp.path());
    let cfg = cfg.to_string_lossy().into_owned();
    for rule in control::trigger::names() {
        let (sim, run) = (
            tmp.path().join(format!("sim-{rule}")),
            tmp.path().join(format!("run-{rule}")),
        );
        let args = ["--scenario", "nominal", "--trigger", rule, "--quiet"];
        let simulate: Vec<&str> = ["simulate", cfg.as_str()].into_iter().chain(args).collect();
        run_ok(&simulate, &sim, Duration::from_secs(30));
        let lockstep: Vec<&str> = ["run", cfg.as_str()].into_iter().chain(args).collect();
        let f = run_ok(&lockstep, &run, Duration::from_secs(60));
        assert_same(&sim, &run, &format!("{case} {rule}"));
        assert_eq!(report(&run, "nominal").rule, rule);
        eprintln!("{case} {rule}: lockstep {:?}", f.elapsed);
    }
}

#[test]
fn every_rule_lockstep_equals_simulate_case1() {
    every_rule_lockstep_equals_simulate("case1-state.toml");
}

#[test]
fn every_rule_lockstep_equals_simulate_case2() {
    every_rule_lockstep_equals_simulate("case2-output.toml");
}

#[test]
fn an_unknown_rule_fails_before_any_process() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = config("case1-state.toml").to_string_lossy().into_owned();
    for cmd in ["simulate", "run"] {
        let out = tmp.path().join(cmd);
        let mut c = Coordinator::start(&[cmd, &cfg, "--trigger", "sometimes"], &out);
        let f = c.wait(Duration::from_secs(20));
        assert!(!f.status.success(), "{cmd}");
        assert!(
            f.stderr.contains("--trigger: no rule named \"sometimes\""),
            "{cmd}: {}",
            f.stderr
        );
    }
}
