//! The architecture checks of issue 18 on this workspace. Each test says what is
//! wrong and what to do; `cargo test -p archcheck` runs them alone. The rules and
//! what counts as an import are in ARCHITECTURE.md ("Checks") and in the library's
//! docs (`archcheck::graph`).

use std::fs;

use archcheck::deps;
use archcheck::graph;
use archcheck::tree::Crate;
use archcheck::workspace;

/// The sans-IO crates: the messages, the control core, the design numerics and the
/// report; none may link tokio or zenoh. A name that is not a workspace member is
/// skipped, but at least one must be.
const SANS_IO_CRATES: &[&str] = &["wire", "control", "design", "report"];

/// What the sans-IO crates must not link: tokio and zenoh, and their families
/// (`tokio-util`, `zenoh-config`, …).
const IO_CRATES: &[&str] = &["tokio", "tokio-*", "zenoh", "zenoh-*"];

/// The agent process links none of the crates of scenario files, design numerics,
/// figures and the live view.
const NOT_IN_AGENT: &[&str] = &[
    "toml",
    "delaunator",
    "nalgebra-sparse",
    "csv",
    "plotters",
    "axum",
];

/// Third-party crates whose own dependencies we take as they are: a forbidden crate
/// that reaches the agent only through them is not our choice (zenoh's
/// configuration crate reads TOML with `toml`) and is reported, not failed.
const ACCEPTED_CARRIERS: &[&str] = &["zenoh", "zenoh-*"];

/// The longest a `.rs` file may be.
const MAX_LINES: usize = 500;

#[test]
fn no_import_circles() {
    let root = workspace::root();
    let mut found = Vec::new();
    for member in workspace::members(&root).expect("reading the workspace members") {
        for (label, file) in workspace::crate_roots(&member) {
            let krate = Crate::load(&label, &file).expect("reading the crate's sources");
            for missing in &krate.missing {
                eprintln!("note: {label}: no file for {missing}");
            }
            let edges = graph::edges(&krate);
            for circle in graph::circles(&krate, &edges) {
                found.push(graph::describe(&krate, &circle, &root));
            }
        }
    }
    assert!(
        found.is_empty(),
        "{} import circles. Break each one so that one file of it no longer names the \
         other's items: move what both need into a file of its own that depends on \
         neither, or pass it in; a mod.rs that calls or re-exports its children must not \
         also define what they use from it (`super::X`). The edges, with the lines making \
         them:\n\n{}",
        found.len(),
        found.join("\n")
    );
}

#[test]
fn agent_links_no_scenario_design_or_coordinator_crates() {
    let root = workspace::root();
    let findings = deps::forbidden_in(&root, "agent", NOT_IN_AGENT, ACCEPTED_CARRIERS)
        .unwrap_or_else(|e| panic!("{e}"));
    let (carried, ours): (Vec<_>, Vec<_>) = findings.into_iter().partition(|f| f.carried);
    for f in &carried {
        eprintln!(
            "note: {} is in the agent's tree only through zenoh:\n{}",
            f.spec, f.paths
        );
    }
    let listed: Vec<String> = ours
        .iter()
        .map(|f| {
            format!(
                "{} gets in by (`cargo tree -i {} -p agent -e normal`):\n{}",
                f.spec, f.spec, f.paths
            )
        })
        .collect();
    assert!(
        ours.is_empty(),
        "the agent links {}. The agent needs the messages and the control core, not \
         scenario files, design numerics, figures or the live view: move what it uses \
         into a crate without these dependencies (or behind the crate that needs them).\n\n{}",
        ours.iter()
            .map(|f| f.spec.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        listed.join("\n")
    );
}

#[test]
fn sans_io_crates_link_no_tokio_or_zenoh() {
    let root = workspace::root();
    let members = workspace::members(&root).expect("reading the workspace members");
    let present: Vec<&str> = SANS_IO_CRATES
        .iter()
        .copied()
        .filter(|name| members.iter().any(|m| m.name == *name))
        .collect();
    assert!(
        !present.is_empty(),
        "none of SANS_IO_CRATES ({}) is a workspace member: put the sans-IO crates' \
         package names into SANS_IO_CRATES in archcheck/tests/architecture.rs",
        SANS_IO_CRATES.join(", ")
    );
    let mut wrong = Vec::new();
    for name in present {
        let found =
            deps::forbidden_in(&root, name, IO_CRATES, &[]).unwrap_or_else(|e| panic!("{e}"));
        for f in found {
            wrong.push(format!("{name} links {} by:\n{}", f.spec, f.paths));
        }
    }
    assert!(
        wrong.is_empty(),
        "the sans-IO control core must not depend on {} (no runtime, no network, no \
         clock: the simulator and the agents step the same code): keep the I/O in `net`, \
         `agent` and `coordinator`.\n\n{}",
        IO_CRATES.join(" or "),
        wrong.join("\n")
    );
}

#[test]
fn rust_files_are_at_most_500_lines() {
    let root = workspace::root();
    let mut long = Vec::new();
    for file in workspace::rust_files(&root).expect("listing the .rs files") {
        let text = fs::read_to_string(&file).expect("reading a .rs file");
        let lines = text.lines().count();
        if lines > MAX_LINES {
            let shown = file
                .strip_prefix(&root)
                .unwrap_or(&file)
                .display()
                .to_string();
            long.push(format!("{shown}: {lines} lines"));
        }
    }
    assert!(
        long.is_empty(),
        "files longer than {MAX_LINES} lines: split each by job (one type or one step \
         per file, tests in a `tests.rs` beside it):\n{}",
        long.join("\n")
    );
}
