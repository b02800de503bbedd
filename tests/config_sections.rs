//! The optional run sections of a scenario file — `[network]` (the channel model),
//! `[recovery]` (restarts) and `[placement]` (hosts) — broken one way each: the
//! error names the field, and a valid section is read as written.

mod config_support;

use std::process::Command;

use config_support::*;
use design::config::{ConfigError, Swarm};

#[test]
fn network_section_errors_name_the_field() {
    let base = case("case1-state.toml");
    let with = |section: &str| format!("{base}\n{section}\n");
    expect_invalid(
        &with("[network]\nloss = 1.5"),
        "network",
        "loss must be in [0, 1]",
    );
    expect_invalid(
        &with("[network]\ndelay = -1"),
        "network.delay",
        "whole number",
    );
    expect_invalid(
        &with("[network]\njitter_ms = -2.0"),
        "network",
        "jitter_ms must be finite",
    );
    expect_invalid(
        &with("[network]\n[[network.link]]\nto = 12\nloss = 0.5"),
        "network.link[0].to",
        "agent 12 does not exist",
    );
    expect_invalid(
        &with("[network]\n[[network.link]]\nfrom = 2\nloss = 2.0"),
        "network.link[0]",
        "loss must be in [0, 1]",
    );
    match Swarm::from_toml(&with("[network]\nlos = 0.1"), "broken") {
        Err(ConfigError::Parse { message }) => assert!(message.contains("los"), "{message}"),
        other => panic!("expected a parse error, got {other:?}"),
    }
    let ok = Swarm::from_toml(&with("[network]\nseed = 3\nloss = 0.25"), "ok").expect("valid");
    assert_eq!((ok.network.seed, ok.network.base.loss), (3, 0.25));
    assert!(!ok.network.is_perfect());
    assert!(Swarm::from_toml(&base, "c1").unwrap().network.is_perfect());
}

#[test]
fn recovery_section_errors_name_the_field() {
    let base = case("case1-state.toml");
    let with = |section: &str| format!("{base}\n{section}\n");
    expect_invalid(
        &with("[recovery]\nrestart = \"always\""),
        "recovery.restart",
        "\"always\" is not",
    );
    expect_invalid(
        &with("[recovery]\nrestart = \"on-failure\"\nmax_restarts = -1"),
        "recovery.max_restarts",
        "must be in 0..=1000",
    );
    let ok = Swarm::from_toml(&with("[recovery]\nrestart = \"on-failure\""), "ok").expect("valid");
    assert!(ok.recovery.restart_on_failure);
    assert_eq!(ok.recovery.max_restarts, 3);
    assert!(
        !Swarm::from_toml(&base, "c1")
            .unwrap()
            .recovery
            .restart_on_failure
    );
}

#[test]
fn placement_section_errors_name_the_field() {
    let base = case("case1-state.toml");
    let with = |section: &str| format!("{base}\n{section}\n");
    expect_invalid(
        &with("[placement.agents]\nalpha = [1, 2, 3, 4, 5]\nbeta = [6, 7, 8, 9, 99]"),
        "placement.agents.beta[4]",
        "agent 99 does not exist",
    );
    expect_invalid(
        &with("[placement.agents]\nalpha = [1, 2, 3, 4, 5]\nbeta = [5, 6, 7, 8, 9, 10]"),
        "placement.agents.beta[0]",
        "already placed on alpha",
    );
    expect_invalid(
        &with("[placement.agents]\nalpha = [1, 2, 3, 4, 5]"),
        "placement.agents",
        "agents 6, 7, 8, 9, 10 are not placed",
    );
    let ok = Swarm::from_toml(
        &with("[placement.agents]\nalpha = [1, 3, 5, 7, 9]\nbeta = [2, 4, 6, 8, 10]"),
        "ok",
    )
    .expect("valid");
    let hosts = ["beta".to_owned(), "alpha".to_owned()];
    assert_eq!(
        ok.placement.assign(&hosts, 10).expect("assignment"),
        [1, 0, 1, 0, 1, 0, 1, 0, 1, 0]
    );
    // The binary refuses a --hosts list that the file's placement does not name,
    // before any process or socket.
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("placed.toml");
    std::fs::write(
        &path,
        with("[placement.agents]\nalpha = [1, 3, 5, 7, 9]\nbeta = [2, 4, 6, 8, 10]"),
    )
    .expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_coordinator"))
        .arg("run")
        .arg(&path)
        .args(["--hosts", "alpha,gamma", "--out"])
        .arg(dir.path().join("o"))
        .output()
        .expect("coordinator");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(
            "placement.agents: places agents on alpha, beta but --hosts names alpha, gamma"
        ),
        "{stderr}"
    );
}
