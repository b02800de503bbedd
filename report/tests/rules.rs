//! Every triggering rule on both cases of the paper (Case 1 state-based, Case 2
//! output-based, the nominal row, seed 1), in process. The bounds are stated here:
//!
//! - every rule converges: final leader and follower errors below 0.05;
//! - the event-triggered rules (adaptive, static, dynamic, periodic-event) let every
//!   agent trigger at least once and spend at most 15 % of the instants;
//! - `continuous` broadcasts at every instant k = 1 … N−1 (k = 0 is the initial
//!   broadcast), `periodic` exactly at k = P, 2P, …, `periodic-event` only there;
//! - `static` keeps every adaptive parameter at its initial value at every instant;
//! - `dynamic` keeps ηᵢ ≥ 0 at every instant and, on these runs, spends no more
//!   events than `adaptive` (its events need fᵢ > 0 and more);
//! - `adaptive`, the default, gives the counts of README's Table 2 (Case 1).

use control::reference::Reference;
use control::trigger::{Params, Periodic, TriggerRule};
use design::config::{Role, Swarm};

fn load(name: &str) -> Swarm {
    let path = format!("{}/../configs/{name}", env!("CARGO_MANIFEST_DIR"));
    Swarm::load(std::path::Path::new(&path)).unwrap()
}

const CASES: [&str; 2] = ["case1-state.toml", "case2-output.toml"];

/// Runs `rule` on the nominal row; `each` sees the reference after every instant.
fn run(
    case: &str,
    rule: &str,
    mut each: impl FnMut(&Reference),
) -> (Swarm, Vec<Vec<u64>>, [f64; 2]) {
    let mut swarm = load(case);
    swarm.set_rule(rule).unwrap();
    let plans = swarm.plans("nominal").unwrap();
    let plan = &plans[0];
    let mut sim = design::reference(&swarm, plan).unwrap();
    while !sim.done() {
        sim.step().unwrap();
        each(&sim);
    }
    let outcomes = sim.outcomes();
    let report = report::build_report(&swarm, plan, "in-process", &outcomes, None, None, 0.0);
    let events = outcomes.into_iter().map(|o| o.events).collect();
    drop(sim);
    (
        swarm,
        events,
        [report.final_leader_error, report.final_follower_error],
    )
}

#[test]
fn every_rule_converges_on_both_cases() {
    for case in CASES {
        for rule in control::trigger::names() {
            let (_, _, err) = run(case, rule, |_| {});
            assert!(
                err[0] < 0.05 && err[1] < 0.05,
                "{case} {rule}: errors {err:?}"
            );
        }
    }
}

#[test]
fn event_triggered_rules_trigger_sparsely_but_everywhere() {
    for case in CASES {
        for rule in ["adaptive", "static", "dynamic", "periodic-event"] {
            let (swarm, events, _) = run(case, rule, |_| {});
            let total: usize = events.iter().map(Vec::len).sum();
            let budget = 0.15 * (swarm.n * swarm.steps) as f64;
            assert!(
                (total as f64) <= budget,
                "{case} {rule}: {total} events > {budget}"
            );
            for (i, e) in events.iter().enumerate() {
                assert!(
                    !e.is_empty(),
                    "{case} {rule}: agent {} never triggered",
                    i + 1
                );
            }
        }
    }
}

#[test]
fn continuous_broadcasts_at_every_instant() {
    for case in CASES {
        let (swarm, events, _) = run(case, "continuous", |_| {});
        let every: Vec<u64> = (1..swarm.steps as u64).collect();
        for e in &events {
            assert_eq!(e, &every, "{case}");
        }
    }
}

#[test]
fn periodic_broadcasts_exactly_every_period() {
    for case in CASES {
        for period in [1u32, 7, 10] {
            let mut swarm = load(case);
            swarm.trigger_params = Params(vec![("period".into(), f64::from(period))]);
            let rule = TriggerRule::build("periodic", &swarm.trigger_params).unwrap();
            assert_eq!(rule, TriggerRule::Periodic(Periodic { period }));
            swarm.trigger_rule = rule;
            let plan = &swarm.plans("nominal").unwrap()[0];
            let mut sim = design::reference(&swarm, plan).unwrap();
            while !sim.done() {
                sim.step().unwrap();
            }
            let grid: Vec<u64> = (1..swarm.steps as u64)
                .filter(|k| k.is_multiple_of(u64::from(period)))
                .collect();
            for i in 0..swarm.n {
                assert_eq!(sim.events(i), grid.as_slice(), "{case} period {period}");
            }
        }
    }
}

#[test]
fn periodic_event_triggers_only_on_its_grid() {
    for case in CASES {
        let (swarm, events, _) = run(case, "periodic-event", |_| {});
        let TriggerRule::PeriodicEvent(rule) = swarm.trigger_rule else {
            panic!("{case}: not periodic-event");
        };
        let p = u64::from(rule.period);
        for e in &events {
            assert!(e.iter().all(|k| k.is_multiple_of(p)), "{case}: {e:?}");
        }
    }
}

#[test]
fn static_keeps_its_parameters_at_their_initial_values() {
    for case in CASES {
        let init = load(case).adaptive;
        let mut checked = 0;
        let (swarm, _, _) = run(case, "static", |sim| {
            for node in &sim.nodes {
                let a = node.agent().adaptive();
                match node.role() {
                    Role::Leader => assert_eq!(a.gamma, Some(init.gamma0)),
                    Role::Follower => {
                        assert_eq!(a.varphi, Some(init.varphi0));
                        assert_eq!(a.phi, Some(init.phi0));
                        assert_eq!(a.d, Some(init.d0));
                    }
                }
            }
            checked += 1;
        });
        assert_eq!(checked, swarm.steps, "{case}");
    }
    // The adaptive rule does move them (the check above is not vacuous).
    let mut swarm = load(CASES[0]);
    swarm.set_rule("adaptive").unwrap();
    let plan = &swarm.plans("nominal").unwrap()[0];
    let mut sim = design::reference(&swarm, plan).unwrap();
    while !sim.done() {
        sim.step().unwrap();
    }
    assert_ne!(
        sim.nodes[0].agent().adaptive().gamma,
        Some(swarm.adaptive.gamma0)
    );
}

#[test]
fn dynamic_keeps_eta_nonnegative_and_spends_no_more_than_adaptive() {
    for case in CASES {
        let mut etas = 0usize;
        let (_, events, _) = run(case, "dynamic", |sim| {
            for node in &sim.nodes {
                let eta = node.agent().trigger.eta().expect("dynamic has η");
                assert!(eta >= 0.0 && eta.is_finite(), "{case}: η = {eta}");
                etas += 1;
            }
        });
        assert!(etas > 0);
        // Fewer events than the paper's rule alone on these runs (η only delays).
        let (_, adaptive, _) = run(case, "adaptive", |_| {});
        let total = |e: &[Vec<u64>]| e.iter().map(Vec::len).sum::<usize>();
        assert!(total(&events) <= total(&adaptive), "{case}");
    }
}

#[test]
fn adaptive_is_the_default_and_gives_table_2_as_before() {
    let swarm = load(CASES[0]);
    assert_eq!(
        swarm.trigger_rule,
        TriggerRule::Adaptive(control::trigger::Adaptive)
    );
    let (_, events, _) = run(CASES[0], "adaptive", |_| {});
    let counts: Vec<usize> = events.iter().map(Vec::len).collect();
    assert_eq!(counts, vec![26, 19, 23, 22, 110, 87, 90, 95, 65, 46]);
}
