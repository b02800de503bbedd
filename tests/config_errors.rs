//! Scenario files broken in exactly one way each: every one must give an error that
//! names the field (and never a panic), both through the library and through the
//! `coordinator` binary, before anything is spawned.

mod config_support;

use std::process::Command;

use config_support::*;
use design::config::{ConfigError, Swarm};

#[test]
fn both_cases_are_valid() {
    let c1 = Swarm::from_toml(&case("case1-state.toml"), "c1").expect("case 1");
    assert_eq!((c1.n, c1.scenarios.len(), c1.steps), (10, 6, 1000));
    let c2 = Swarm::from_toml(&case("case2-output.toml"), "c2").expect("case 2");
    assert_eq!((c2.n, c2.scenarios.len(), c2.steps), (7, 6, 2500));
}

#[test]
fn unknown_field_is_named() {
    let text = replace_once(
        &case("case1-state.toml"),
        "leaders = [1, 2, 3, 4]",
        "leaders = [1, 2, 3, 4]\ncolour = \"red\"",
    );
    match Swarm::from_toml(&text, "broken") {
        Err(ConfigError::Parse { message }) => {
            assert!(message.contains("colour"), "{message}");
            assert!(message.contains("unknown field"), "{message}");
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn wrong_matrix_shape_is_named() {
    let text = replace_once(
        &case("case1-state.toml"),
        "B = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [-1.0, 1.0, 1.0]]",
        "B = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]",
    );
    expect_invalid(&text, "system.B", "3 rows");
    let text = replace_once(
        &case("case1-state.toml"),
        "[2.0, 4.0, 0.0], [-2.0, -4.0, 0.0]",
        "[2.0, 4.0], [-2.0, -4.0, 0.0]",
    );
    expect_invalid(
        &text,
        "formation.nominal[1]",
        "has 3 entries but row 0 has 2",
    );
    let text = replace_once(
        &case("case1-state.toml"),
        "R1 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
        "R1 = [[1.0, 0.0], [0.0, 1.0]]",
    );
    expect_invalid(&text, "system.R1", "3 rows");
}

#[test]
fn too_few_leaders() {
    let text = replace_once(
        &case("case1-state.toml"),
        "leaders = [1, 2, 3, 4]",
        "leaders = [1, 2, 3]",
    );
    expect_invalid(&text, "formation.leaders", "4");
}

#[test]
fn leaders_not_affinely_spanning() {
    // Agents 1, 5, 6, 7 all lie in the plane z = 0.
    let text = replace_once(
        &case("case1-state.toml"),
        "leaders = [1, 2, 3, 4]",
        "leaders = [1, 5, 6, 7]",
    );
    expect_invalid(&text, "formation.leaders", "span");
}

#[test]
fn agent_that_does_not_exist() {
    let text = replace_once(&case("case1-state.toml"), "[8, 10],", "[8, 12],");
    let msg = expect_invalid(&text, "formation.edges[25]", "agent 12 does not exist");
    assert_eq!(
        msg,
        "formation.edges[25]: agent 12 does not exist (agents are 1..=10)"
    );
}

#[test]
fn graph_without_a_valid_stress() {
    // Without the diagonal (2, 6), Case 2's square admits no equilibrium stress.
    let text = replace_once(&case("case2-output.toml"), ", [2, 6]]", "]");
    expect_invalid(&text, "formation.edges", "stress");
}

#[test]
fn singular_omega_ff() {
    // An eighth agent joins Case 2 with two edges, but the explicit stress gives
    // those edges no weight: Ω is still an equilibrium stress, yet the new follower's
    // row of Ω_ff is zero, so the followers cannot be localized.
    let mut text = case("case2-output.toml");
    text = replace_once(
        &text,
        "[1.0, 0.0, 1.0, 0.0], [0.0, 0.0, 1.0, 0.0],\n]",
        "[1.0, 0.0, 1.0, 0.0], [0.0, 0.0, 1.0, 0.0],\n  [0.5, 0.0, 0.5, 0.0],\n]",
    );
    text = replace_once(&text, ", [2, 6]]", ", [2, 6], [8, 5], [8, 7]]");
    let s = 1.0 / 27f64.sqrt();
    let w = |x: f64| x * s;
    // Case 2's unique unit-norm stress, edges (1,2),(1,4),(1,7),(2,3),(2,6),(3,4),(4,5),(5,6),(6,7).
    let weights = [
        ((1, 2), 1.0),
        ((1, 4), -1.0),
        ((1, 7), 2.0),
        ((2, 3), 2.0),
        ((2, 6), -1.0),
        ((3, 4), 2.0),
        ((4, 5), 2.0),
        ((5, 6), 2.0),
        ((6, 7), 2.0),
    ];
    let mut omega = [[0.0f64; 8]; 8];
    for ((i, j), x) in weights {
        let (i, j) = (i - 1, j - 1);
        omega[i][j] -= w(x);
        omega[j][i] -= w(x);
        omega[i][i] += w(x);
        omega[j][j] += w(x);
    }
    let rows: Vec<String> = omega
        .iter()
        .map(|r| {
            format!(
                "[{}]",
                r.iter()
                    .map(|x| format!("{x:?}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    text = replace_once(
        &text,
        "position_components = [0, 2]",
        &format!(
            "position_components = [0, 2]\nstress = [{}]",
            rows.join(", ")
        ),
    );
    // Table 3 counts seven agents; this swarm has eight.
    let text = strip_paper_events(&text);
    expect_invalid(&text, "formation.stress", "Ω_ff");
}

fn strip_paper_events(text: &str) -> String {
    text.lines()
        .filter(|l| !l.starts_with("paper_events"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn non_stabilizable_pair() {
    let text = replace_once(
        &case("case1-state.toml"),
        "B = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [-1.0, 1.0, 1.0]]",
        "B = [[1.0], [0.0], [0.0]]",
    );
    let text = replace_once(
        &text,
        "A = [[1.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 1.0]]",
        "A = [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]]",
    );
    expect_invalid(&text, "system.B", "stabilizable");
}

#[test]
fn non_finite_number() {
    let text = replace_once(
        &case("case1-state.toml"),
        "A = [[1.0, 1.0, 0.0],",
        "A = [[1.0, nan, 0.0],",
    );
    expect_invalid(&text, "system.A[0][1]", "not a finite number");
    let text = replace_once(
        &case("case1-state.toml"),
        "mu = 1.0, varpi = 1.0 }\nfollower",
        "mu = inf, varpi = 1.0 }\nfollower",
    );
    expect_invalid(&text, "trigger.leader.mu", "not a finite number");
}

#[test]
fn non_positive_dt() {
    let text = replace_once(&case("case1-state.toml"), "dt = 0.01", "dt = 0.0");
    expect_invalid(&text, "simulation.dt", "must be > 0");
    let text = replace_once(&case("case1-state.toml"), "dt = 0.01", "dt = -0.01");
    expect_invalid(&text, "simulation.dt", "must be > 0");
}

#[test]
fn unreachable_target_names_the_leader() {
    // Case 2 with a target velocity: U₂Ap* ≠ 0 (Remark 3 (2)).
    let text = replace_once(
        &case("case2-output.toml"),
        "Gamma = [[2.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 2.0, 0.0], [0.0, 0.0, 0.0, 0.0]]",
        "Gamma = [[2.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 2.0, 0.0], [0.0, 0.0, 0.0, 0.0]]",
    );
    let msg = expect_invalid(&text, "scenario[2] (scale-up)", "leader 1");
    assert!(msg.contains("U2"), "{msg}");
}

#[test]
fn the_binary_reports_config_errors_without_panicking() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("broken.toml");
    let text = replace_once(&case("case1-state.toml"), "dt = 0.01", "dt = 0.0");
    std::fs::write(&path, text).unwrap();
    for sub in ["simulate", "design", "run"] {
        let out = Command::new(env!("CARGO_BIN_EXE_coordinator"))
            .arg(sub)
            .arg(&path)
            .current_dir(dir.path())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{sub}: {stderr}");
        assert!(
            stderr.contains("simulation.dt: must be > 0"),
            "{sub}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{sub}: {stderr}");
    }
}

/// Case 2's unique unit-norm stress as `stress_weights`, in the file's edge order
/// (1,2),(2,3),(3,4),(4,5),(5,6),(6,7),(7,1),(1,4),(2,6).
fn case2_weights() -> Vec<f64> {
    let s = 27f64.sqrt();
    [1.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, -1.0, -1.0]
        .iter()
        .map(|x| x / s)
        .collect()
}

fn with_stress_fields(extra: &str) -> String {
    replace_once(
        &case("case2-output.toml"),
        "position_components = [0, 2]",
        &format!("position_components = [0, 2]\n{extra}"),
    )
}

fn weights_line(w: &[f64]) -> String {
    let parts: Vec<String> = w.iter().map(|x| format!("{x:?}")).collect();
    format!("stress_weights = [{}]", parts.join(", "))
}

#[test]
fn stress_weights_and_method_fields() {
    // Valid: the explicit weights give exactly the designed neighbour weights.
    let designed = Swarm::from_toml(&case("case2-output.toml"), "c2").expect("case 2");
    let given = Swarm::from_toml(&with_stress_fields(&weights_line(&case2_weights())), "c2")
        .expect("case 2 with stress_weights");
    for (a, b) in designed.neighbours.iter().zip(&given.neighbours) {
        for (x, y) in a.iter().zip(b) {
            assert_eq!(x.index, y.index);
            assert!((x.weight - y.weight).abs() < 1e-12);
        }
    }
    for method in ["sdp", "local", "auto"] {
        let line = format!("stress_method = \"{method}\"");
        let r = Swarm::from_toml(&with_stress_fields(&line), "c2");
        // If the local method cannot stress Case 2 (wheel-like graph), it must say so.
        match (method, r) {
            ("local", Err(e)) => {
                assert_eq!(e.field(), Some("formation.edges"), "{e}");
                assert!(e.to_string().contains("local stress method"), "{e}");
            }
            (_, r) => {
                r.unwrap_or_else(|e| panic!("stress_method = {method}: {e}"));
            }
        }
    }
    // Wrong count, both forms, method with an explicit stress, unknown method,
    // a weight that breaks the equilibrium, a non-finite weight.
    let w = case2_weights();
    let msg = expect_invalid(
        &with_stress_fields(&weights_line(&w[1..])),
        "formation.stress_weights",
        "has 8 entries but formation.edges has 9",
    );
    assert!(
        msg.starts_with("formation.stress_weights: has 8 entries"),
        "{msg}"
    );
    let both = format!("{}\nstress = [[0.0]]", weights_line(&w));
    expect_invalid(
        &with_stress_fields(&both),
        "formation.stress_weights",
        "formation.stress",
    );
    let method_too = format!("{}\nstress_method = \"local\"", weights_line(&w));
    expect_invalid(
        &with_stress_fields(&method_too),
        "formation.stress_method",
        "only applies when the stress is designed",
    );
    expect_invalid(
        &with_stress_fields("stress_method = \"magic\""),
        "formation.stress_method",
        "\"magic\" is not a stress method",
    );
    let mut bent = w.clone();
    bent[3] *= 1.5;
    expect_invalid(
        &with_stress_fields(&weights_line(&bent)),
        "formation.stress_weights",
        "equilibrium",
    );
    let mut neg = w.clone();
    neg.iter_mut().for_each(|x| *x = -*x);
    expect_invalid(
        &with_stress_fields(&weights_line(&neg)),
        "formation.stress_weights",
        "positive semidefinite",
    );
    let nan = weights_line(&w).replacen("stress_weights = [", "stress_weights = [nan, ", 1);
    let nan = nan.replacen(&format!("{:?}, ", w[0]), "", 1);
    expect_invalid(
        &with_stress_fields(&nan),
        "formation.stress_weights[0]",
        "not a finite number",
    );
}

#[test]
fn a_missing_file_is_named_once() {
    let dir = tempfile::tempdir().expect("tempdir");
    let missing = dir.path().join("nowhere.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_coordinator"))
        .arg("design")
        .arg(&missing)
        .output()
        .expect("running the coordinator");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("cannot read {}", missing.display())),
        "{err}"
    );
    // The I/O error once, not once for the message and again for its source.
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
}

#[test]
fn the_stress_scale_is_chosen_or_checked() {
    let text = case("case1-state.toml");
    expect_invalid(
        &replace_once(&text, "stress_scale = 1.0", "stress_scale = \"fast\""),
        "formation.stress_scale",
        "neither \"auto\" nor a number",
    );
    expect_invalid(
        &replace_once(&text, "stress_scale = 1.0", "stress_scale = -2.0"),
        "formation.stress_scale",
        "not a positive number",
    );
    let one = Swarm::from_toml(&text, "c1").unwrap();
    assert!(!one.stress_scale.auto && one.stress_scale.scale == 1.0);
    let two = Swarm::from_toml(
        &replace_once(&text, "stress_scale = 1.0", "stress_scale = 2.0"),
        "c1",
    )
    .unwrap();
    let auto = Swarm::from_toml(
        &replace_once(&text, "stress_scale = 1.0", "stress_scale = \"auto\""),
        "c1",
    )
    .unwrap();
    assert!(auto.stress_scale.auto && auto.stress_scale.admissible());
    assert_eq!(auto.stress_scale.scale, auto.stress_scale.admissible);
    for ((a, b), c) in one
        .neighbours
        .iter()
        .zip(&two.neighbours)
        .zip(&auto.neighbours)
    {
        for ((x, y), z) in a.iter().zip(b).zip(c) {
            assert_eq!(y.weight, 2.0 * x.weight);
            assert_eq!(z.weight, auto.stress_scale.scale * x.weight);
        }
    }
    // Without the line a designed stress is scaled automatically.
    let unset = Swarm::from_toml(&replace_once(&text, "stress_scale = 1.0", ""), "c1").unwrap();
    assert_eq!(unset.stress_scale.scale, auto.stress_scale.scale);
    // A scale far beyond the Euler step's limit loads, with a warning that says so.
    let huge = Swarm::from_toml(
        &replace_once(&text, "stress_scale = 1.0", "stress_scale = 40.0"),
        "c1",
    )
    .unwrap();
    assert!(huge.stress_scale.beyond_limit());
    let warnings = huge.warnings(huge.duration).join("\n");
    assert!(warnings.contains("expected to diverge"), "{warnings}");
}
