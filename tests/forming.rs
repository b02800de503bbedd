//! Formations that form (issue 17): generated swarms converge within the target
//! (every agent within 1e-2 of the formation's diameter within 60 s of simulated time at
//! dt = 0.01), in `simulate` and in lockstep over agent processes, and a design built to
//! diverge (an oversized stress scale) stops with an error naming the agent, the instant
//! and the quantity in `simulate`, lockstep and real time — never a report of NaNs.
//!
//! The sizes are the ones CI can afford (100 agents in process, 50 over processes); the
//! 300- and 1000-agent figures are in `cargo bench -p common --bench convergence`.

mod runtime_support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use runtime_support::*;

/// `coordinator generate --agents n --seed 3 --duration D` with the defaults (a tenth
/// The formation formed within the target: converged at 1e-2 of the diameter, t_ε
/// within the run, no NaN anywhere in the report.
fn assert_formed(r: &report::Report, within_s: f64) {
    let f = r.formed.expect("report.json has `formed`");
    assert_eq!(f.tolerance_rel, 1e-2);
    assert!(
        f.converged && f.final_error <= f.tolerance,
        "not formed: largest error {} against {} (diameter {})",
        f.final_error,
        f.tolerance,
        f.diameter
    );
    let t = f.t_eps_s.expect("t_ε of a converged run with full traces");
    assert!(t <= within_s, "t_ε = {t} s");
    assert!(
        f.diameter > 10.0,
        "a formation 20 across, not {}",
        f.diameter
    );
    assert!(r.final_follower_error.is_finite() && r.final_leader_error.is_finite());
    assert!(r.final_follower_error <= f.tolerance);
}

#[test]
fn a_generated_hundred_agents_form_within_a_minute_in_process() {
    let tmp = tempfile::tempdir().unwrap();
    let config = generate(tmp.path(), 100, 3, 60.0);
    let out = tmp.path().join("sim");
    simulate_with(&config, "nominal", &out, &["--trace-every", "10"]);
    let r = report(&out, "nominal");
    assert_eq!(r.steps, 6000);
    assert_formed(&r, 60.0);
    // The table says so too.
    let text = Command::new(bin())
        .arg("simulate")
        .arg(&config)
        .args(["--scenario", "nominal", "--trace-every", "100", "--out"])
        .arg(tmp.path().join("again"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&text.stdout);
    assert!(stdout.contains("formed: yes"), "{stdout}");
}

#[test]
fn a_generated_fifty_agents_form_in_lockstep_equal_to_simulate() {
    let _guard = serial();
    let tmp = tempfile::tempdir().unwrap();
    let config = generate(tmp.path(), 50, 3, 30.0);
    let sim = tmp.path().join("sim");
    simulate_with(&config, "nominal", &sim, &["--trace-every", "10"]);
    let run = tmp.path().join("run");
    let c = config.to_str().unwrap();
    let done = run_ok(
        &["run", c, "--scenario", "nominal", "--trace-every", "10"],
        &run,
        Duration::from_secs(300),
    );
    assert!(done.stdout.contains("formed: yes"), "{}", done.stdout);
    let (a, b) = (report(&sim, "nominal"), report(&run, "nominal"));
    assert_formed(&b, 30.0);
    for (x, y) in a.agents.iter().zip(&b.agents) {
        assert_eq!(x.events, y.events, "agent {} events", x.id);
        assert_eq!(x.final_state, y.final_state, "agent {} final state", x.id);
        let w = y.wire.as_ref().unwrap();
        assert_eq!(w.events_counted, w.events_reported, "agent {}", x.id);
    }
    // Judged from the traces over processes as in process: the same verdict, t_ε at the
    // traces' row spacing (10 instants) instead of every instant.
    let (fa, fb) = (a.formed.unwrap(), b.formed.unwrap());
    assert_eq!(
        (fa.converged, fa.final_error),
        (fb.converged, fb.final_error)
    );
    let (ta, tb) = (fa.t_eps_s.unwrap(), fb.t_eps_s.unwrap());
    assert!(
        tb >= ta && tb - ta <= 0.1 + 1e-9,
        "t_ε {ta} in process, {tb} from traces"
    );
}

/// Case 1 with Ω scaled far beyond the stability limit of its Euler step.
fn oversized(dir: &Path) -> PathBuf {
    let text = read(&config("case1-state.toml"));
    assert!(text.contains("stress_scale = 1.0"));
    let path = dir.join("case1-oversized.toml");
    std::fs::write(
        &path,
        text.replace("stress_scale = 1.0", "stress_scale = 40.0"),
    )
    .unwrap();
    path
}

/// The error names an agent, an instant and the quantity, and no report was written.
fn assert_diverged(stderr: &str, out: &Path) {
    assert!(
        stderr.contains("diverged at instant") && stderr.contains("is not finite"),
        "{stderr}"
    );
    let agent = stderr
        .split("agent ")
        .filter_map(|s| s.split_whitespace().next())
        .find_map(|w| w.parse::<usize>().ok());
    assert!(agent.is_some_and(|a| (1..=10).contains(&a)), "{stderr}");
    assert!(
        !out.join("nominal").join("report.json").exists(),
        "a diverged run wrote a report"
    );
}

#[test]
fn an_oversized_stress_is_warned_and_stops_every_mode_naming_the_agent() {
    let _guard = serial();
    let tmp = tempfile::tempdir().unwrap();
    let config = oversized(tmp.path());
    let design = Command::new(bin())
        .arg("design")
        .arg(&config)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&design.stdout);
    assert!(
        text.contains("warning: formation.stress_scale = 40") && text.contains("diverge"),
        "{text}"
    );

    let out = tmp.path().join("sim");
    let sim = Command::new(bin())
        .arg("simulate")
        .arg(&config)
        .args(["--scenario", "nominal", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!sim.status.success());
    let stderr = String::from_utf8_lossy(&sim.stderr);
    assert!(
        stderr.contains("warning: formation.stress_scale"),
        "{stderr}"
    );
    assert_diverged(&stderr, &out);

    for mode in ["lockstep", "realtime"] {
        let out = tmp.path().join(mode);
        let mut c = Coordinator::start(
            &[
                "run",
                config.to_str().unwrap(),
                "--scenario",
                "nominal",
                "--mode",
                mode,
            ],
            &out,
        );
        let f = c.wait(Duration::from_secs(60));
        assert!(!f.status.success(), "{mode}: {}", f.stdout);
        assert!(f.stderr.contains("failed: agent"), "{mode}: {}", f.stderr);
        assert_diverged(&f.stderr, &out);
    }
}
