//! Each rule's decision on its own, without a swarm (the swarm-level tests are in
//! `design/tests/rules.rs`).

use super::*;

fn dynamic(beta: f64, theta: f64, eta0: f64) -> Trigger {
    Trigger::new(TriggerRule::Dynamic(Dynamic { beta, theta, eta0 }))
}

#[test]
fn adaptive_and_static_fire_on_a_positive_function() {
    for rule in [TriggerRule::Adaptive(Adaptive), TriggerRule::Static(Static)] {
        let t = Trigger::new(rule);
        assert!(t.fires(5, || 1e-12));
        assert!(!t.fires(5, || 0.0));
        assert!(!t.fires(5, || -1.0));
    }
    assert!(Trigger::new(TriggerRule::Adaptive(Adaptive)).adapts());
    assert!(!Trigger::new(TriggerRule::Static(Static)).adapts());
}

#[test]
fn periodic_fires_exactly_on_its_grid_and_never_evaluates_f() {
    let t = Trigger::new(TriggerRule::Periodic(Periodic { period: 4 }));
    let fired: Vec<u64> = (0..20)
        .filter(|&k| t.fires(k, || panic!("periodic evaluated f")))
        .collect();
    assert_eq!(fired, vec![4, 8, 12, 16]);
}

#[test]
fn periodic_event_checks_only_on_its_grid() {
    let t = Trigger::new(TriggerRule::PeriodicEvent(PeriodicEvent { period: 3 }));
    let mut evaluated = Vec::new();
    for k in 0..10 {
        let fired = t.fires(k, || {
            evaluated.push(k);
            1.0
        });
        assert_eq!(fired, k > 0 && k.is_multiple_of(3), "k = {k}");
    }
    assert_eq!(evaluated, vec![3, 6, 9]);
    assert!(!t.fires(6, || -1.0));
}

#[test]
fn continuous_fires_at_every_instant_after_t0() {
    let t = Trigger::new(TriggerRule::Continuous(Continuous));
    assert!(!t.fires(0, || panic!()));
    assert!((1..1000).all(|k| t.fires(k, || panic!())));
}

#[test]
fn dynamic_fires_later_than_the_static_condition() {
    // η = 2, θ = 1: f = 1 (slack −1) is not enough, f = 3 is.
    let t = dynamic(1.0, 1.0, 2.0);
    assert!(!t.fires(1, || 1.0));
    assert!(t.fires(1, || 3.0));
    // Never fires without the paper's condition f > 0 (η ≥ 0).
    assert!(!t.fires(1, || 0.0));
    assert!(!dynamic(1.0, 1.0, 0.0).fires(1, || -1e-9));
}

#[test]
fn dynamic_eta_follows_its_euler_step_and_stays_nonnegative() {
    let mut t = dynamic(2.0, 1.0, 1.0);
    // η₁ = η₀ + dt(−β η₀ + s), s = −f = 0.5: 1 + 0.1(−2 + 0.5) = 0.85.
    t.after_step(0.1, -0.5);
    assert_eq!(t.eta(), Some(1.0 + 0.1 * (-2.0 * 1.0 + 0.5)));
    // A large negative slack would drive η below 0: clamped.
    t.after_step(0.1, 100.0);
    assert_eq!(t.eta(), Some(0.0));
    // A non-finite slack (leader without a target) leaves η alone.
    t.after_step(0.1, -1.0);
    let before = t.eta();
    t.after_step(0.1, f64::NEG_INFINITY);
    assert_eq!(t.eta(), before);
    assert_eq!(Trigger::new(TriggerRule::Adaptive(Adaptive)).eta(), None);
}

#[test]
fn rules_are_built_by_name_and_checked() {
    let none = Params::default();
    for name in names() {
        let rule = TriggerRule::build(name, &none).unwrap();
        assert_eq!(rule.name(), name);
        // The spec a slice carries builds the same rule.
        assert_eq!(TriggerRule::from_spec(&rule.spec()).unwrap(), rule);
    }
    assert_eq!(
        TriggerRule::build("never", &none).unwrap_err().field,
        "trigger.rule"
    );
    let p = |name: &str, v: f64| Params(vec![(name.to_owned(), v)]);
    assert_eq!(
        TriggerRule::build("periodic", &p("period", 0.0))
            .unwrap_err()
            .field,
        "trigger.period"
    );
    assert_eq!(
        TriggerRule::build("periodic", &p("period", 2.5))
            .unwrap_err()
            .field,
        "trigger.period"
    );
    assert_eq!(
        TriggerRule::build("dynamic", &p("theta", f64::NAN))
            .unwrap_err()
            .field,
        "trigger.theta"
    );
    // The defaults are the ones fixed before any run.
    assert_eq!(
        TriggerRule::build("periodic-event", &none).unwrap(),
        TriggerRule::PeriodicEvent(PeriodicEvent { period: 10 })
    );
    let names: Vec<&str> = all_params().iter().map(|p| p.name).collect();
    assert_eq!(names, ["beta", "theta", "eta0", "period"]);
    assert!(help().starts_with("adaptive ("));
}

/// Every rule file of `trigger/` is in the `rules!` registry (a file left out would
/// not even be compiled), and every registered rule has a name of its own.
#[test]
fn every_rule_file_is_registered() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/trigger");
    let infrastructure = ["mod", "rule", "tests"];
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let Some(stem) = path.file_stem().and_then(|s| s.to_str()) else {
            continue;
        };
        if path.extension().is_some_and(|e| e == "rs") && !infrastructure.contains(&stem) {
            assert!(
                super::MODULES.contains(&stem),
                "control/src/trigger/{stem}.rs is not in the rules! registry of \
                 trigger/mod.rs: add one line `Variant => {stem}::Type,`"
            );
        }
    }
    let names = super::names();
    for (i, n) in names.iter().enumerate() {
        assert!(!names[..i].contains(n), "two rules are called {n:?}");
    }
    assert_eq!(names.len(), super::MODULES.len());
}
