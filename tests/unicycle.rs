//! Case 2 on unicycles (56) (`configs/case2-unicycle.toml`, issue 9): the scenario's
//! `[plant]` errors name their field; the six rows of Table 1 converge on the
//! vehicles within stated bounds, beside the same runs on the linear plant; and
//! lockstep over real agent processes equals `simulate` to the bit.

mod runtime_support;

use std::time::Duration;

use design::config::{ConfigError, Swarm};
use report::Report;
use runtime_support::*;

fn unicycle_text() -> String {
    std::fs::read_to_string(config("case2-unicycle.toml")).expect("config")
}

/// Loads `text`, expecting an error on `field` whose message contains `needle`.
fn expect_invalid(text: &str, field: &str, needle: &str) {
    match Swarm::from_toml(text, "broken") {
        Err(e) => {
            assert_eq!(e.field(), Some(field), "wrong field in: {e}");
            assert!(
                e.to_string().contains(needle),
                "{e} should mention {needle:?}"
            );
        }
        Ok(_) => panic!("expected an error on {field}"),
    }
}

#[test]
fn plant_errors_name_the_field() {
    let good = unicycle_text();
    let swarm = Swarm::from_toml(&good, "u").expect("case2-unicycle.toml is valid");
    assert_eq!(swarm.plant.name(), "unicycle");
    let with = |from: &str, to: &str| {
        assert_eq!(good.matches(from).count(), 1, "{from:?}");
        good.replacen(from, to, 1)
    };
    expect_invalid(
        &with("model = \"unicycle\"", "model = \"bicycle\""),
        "plant.model",
        "bicycle",
    );
    expect_invalid(&with("min_speed = 0.05", ""), "plant.min_speed", "missing");
    expect_invalid(
        &with("min_speed = 0.05", "min_speed = 0.0"),
        "plant.min_speed",
        "> 0",
    );
    expect_invalid(
        &with("min_speed = 0.05", "min_speed = -1.0"),
        "plant.min_speed",
        "> 0",
    );
    expect_invalid(
        &with("model = \"unicycle\"", "model = \"linear\""),
        "plant.min_speed",
        "only",
    );
    match Swarm::from_toml(
        &with("min_speed = 0.05", "min_speed = 0.05\nwheel = 1.0"),
        "b",
    ) {
        Err(ConfigError::Parse { message }) => assert!(message.contains("wheel"), "{message}"),
        other => panic!("expected a parse error naming `wheel`, got {other:?}"),
    }
    // Case 1's plant is not the double integrator the unicycle is linearized to.
    let case1 = std::fs::read_to_string(config("case1-state.toml")).expect("case 1");
    let text = format!("{case1}\n[plant]\nmodel = \"unicycle\"\nmin_speed = 0.1\n");
    expect_invalid(&text, "plant.model", "double integrators");
}

/// Bounds at t = 25 s on every row, and why:
/// - leaders ‖pᵢ − p*ᵢ‖ < 5e-3: measured 1.4–1.8e-3 with v_min = 0.05 (the linear
///   plant: 1.1–1.8e-4). At rest the guard attenuates the lateral acceleration by
///   |v̄|/v_min, which leaves a residual that grows with v_min (3e-4 at 0.02, 1e-2 at
///   0.1, 1e-1 at 0.3); the bound is about 3× the measured one.
/// - followers ‖pᵢ − (Γaᵢ + b)‖ < 0.1 and within 5 % (+1e-3) of the linear plant's:
///   measured 1.7–6.7e-2 on both plants (the design's slow follower mode sets it,
///   not the vehicles; Case 2 on the linear plant is at the same values).
/// - every vehicle has come to rest (|v̄ᵢ(T)| < v_min, measured ≤ 1.2e-2) and stays in
///   the guard from then on, by t = 20 s (measured 7.7–17.4 s); on the way it passed
///   through low speed for at most 250 steps (10 % of the run; measured 0–118, in
///   1–3 guard episodes in all), so the guard acts almost only at the final rest.
#[test]
fn unicycles_converge_on_all_six_rows() {
    let tmp = tempfile::tempdir().expect("tempdir");
    simulate(&config("case2-unicycle.toml"), "all", tmp.path());
    for row in CASE2 {
        let r: Report = report(tmp.path(), row);
        let lin = r
            .linear_plant
            .expect("a unicycle run is compared with the linear plant");
        assert_eq!(r.plant, "unicycle");
        assert!(
            r.initial_error.leader > 1.0,
            "{row}: starts away from the targets"
        );
        assert!(
            r.final_leader_error < 5e-3,
            "{row}: leaders {}",
            r.final_leader_error
        );
        assert!(
            r.final_follower_error < 0.1,
            "{row}: followers {}",
            r.final_follower_error
        );
        let gap = (r.final_follower_error - lin.final_follower_error).abs();
        assert!(
            gap < 0.05 * lin.final_follower_error + 1e-3,
            "{row}: {r:?} vs {lin:?}"
        );
        for a in &r.agents {
            assert!(a.vehicle.is_some(), "every agent is a unicycle");
            let v = |name: &str| a.figure(name);
            let fig =
                |name: &str| v(name).unwrap_or_else(|| panic!("{row}: agent {}: no {name}", a.id));
            assert!(
                a.final_state.iter().all(|x| x.is_finite()),
                "{row}: agent {}",
                a.id
            );
            assert!(
                fig("final_speed").abs() < 0.05,
                "{row}: agent {} {:?}",
                a.id,
                a.vehicle
            );
            assert!(
                (-std::f64::consts::PI..std::f64::consts::PI).contains(&fig("final_heading_rad"))
            );
            let rest = v("at_rest_from_s").expect("at rest at the end, in the guard");
            assert!(rest < 20.0, "{row}: agent {} {:?}", a.id, a.vehicle);
            let at_rest = r.steps - (rest / r.dt).round() as usize;
            let on_the_way = fig("guard_steps") as usize - at_rest;
            assert!(on_the_way <= 250, "{row}: agent {} {:?}", a.id, a.vehicle);
            assert!(fig("max_turn_rate").is_finite(), "{row}: agent {}", a.id);
            assert!(a.events > 0, "{row}: agent {} never triggered", a.id);
        }
        let trace = read(&tmp.path().join(row).join("trace.csv"));
        assert!(trace.starts_with("k,t,a1.p0") && trace.contains("a7.theta,a7.speed,a7.event"));
        let png = std::fs::read(tmp.path().join(row).join("vehicles.png")).unwrap_or_default();
        assert!(png.len() > 10_000, "{row}: vehicles.png missing or trivial");
    }
}

fn bits(xs: &[f64]) -> Vec<u64> {
    xs.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn lockstep_on_unicycles_equals_simulate() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = with_duration("case2-unicycle.toml", 6.0, tmp.path());
    let (sim, run) = (tmp.path().join("sim"), tmp.path().join("run"));
    simulate(&cfg, "all", &sim);
    let cfg_s = cfg.to_string_lossy().into_owned();
    let f = run_ok(&["run", &cfg_s], &run, Duration::from_secs(60));
    assert!(f.stdout.contains("guard %"), "{}", f.stdout);
    for row in CASE2 {
        let (a, b) = (report(&sim, row), report(&run, row));
        assert_eq!(b.mode, "lockstep");
        assert_eq!(a.linear_plant, b.linear_plant, "{row}");
        for (x, y) in a.agents.iter().zip(&b.agents) {
            assert_eq!(x.events, y.events, "{row}: agent {}", x.id);
            assert_eq!(
                bits(&x.final_state),
                bits(&y.final_state),
                "{row}: agent {}",
                x.id
            );
            assert!(
                x.vehicle.is_some() && y.vehicle.is_some(),
                "{row}: agent {}",
                x.id
            );
            let (vx, vy) = (|n: &str| x.figure(n), |n: &str| y.figure(n));
            assert_eq!(
                vx("guard_steps"),
                vy("guard_steps"),
                "{row}: agent {}",
                x.id
            );
            assert_eq!(
                vx("at_rest_from_s"),
                vy("at_rest_from_s"),
                "{row}: agent {}",
                x.id
            );
            assert_eq!(
                vx("final_heading_rad").map(f64::to_bits),
                vy("final_heading_rad").map(f64::to_bits)
            );
            let w = y.wire.as_ref().expect("wire figures");
            assert_eq!(
                w.events_counted, y.events,
                "{row}: agent {} on the wire",
                x.id
            );
        }
        for file in ["events.csv", "trace.csv"] {
            let (p, q) = (
                read(&sim.join(row).join(file)),
                read(&run.join(row).join(file)),
            );
            assert!(p == q && !p.is_empty(), "{row}: {file} differs");
        }
    }
    eprintln!(
        "case 2 on unicycles, 6 scenarios of 6 s, lockstep: {:?}",
        f.elapsed
    );
}
