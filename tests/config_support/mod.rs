//! What the two config test files share: the shipped cases as text, a one-place
//! edit, and the check that an error names the field.

// Each test file uses its own part of these.
#![allow(dead_code)]

use std::path::PathBuf;

use design::config::Swarm;

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub fn case(name: &str) -> String {
    std::fs::read_to_string(repo().join("configs").join(name)).expect("config file")
}

pub fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "{from:?} must occur once");
    text.replacen(from, to, 1)
}

/// Loads `text`, expecting an `Invalid` error on `field` whose message contains `needle`.
pub fn expect_invalid(text: &str, field: &str, needle: &str) -> String {
    match Swarm::from_toml(text, "broken") {
        Ok(_) => panic!("expected an error on {field}, got a valid swarm"),
        Err(e) => {
            let msg = e.to_string();
            assert_eq!(e.field(), Some(field), "wrong field in: {msg}");
            assert!(msg.contains(needle), "{msg:?} should mention {needle:?}");
            msg
        }
    }
}
