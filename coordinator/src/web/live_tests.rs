//! The live view's plan following and gates on made-up traffic: run ids to plans,
//! a later plan shown only on its coordinator's word, a monitor starting at the plan
//! `run.json` names.

use super::*;

fn follow(selector: &str) -> Follow {
    let path = format!("{}/../configs/case1-state.toml", env!("CARGO_MANIFEST_DIR"));
    let swarm = Swarm::load(std::path::Path::new(&path)).unwrap();
    let plans = swarm.plans(selector).unwrap();
    Follow {
        swarm: Arc::new(swarm),
        plans,
        base_run_id: "77-ab".into(),
        mode: "lockstep".into(),
        config: path,
        out: PathBuf::from("/nonexistent"),
        trust: Trust::default(),
    }
}

#[test]
fn run_ids_map_to_plans() {
    let one = follow("nominal");
    assert_eq!(one.index_of("77-ab"), Some(0));
    assert_eq!(one.index_of("77-ab-1"), None);
    let all = follow("all");
    assert_eq!(all.index_of("77-ab"), None);
    assert_eq!(all.index_of("77-ab-1"), Some(0));
    assert_eq!(all.index_of("77-ab-6"), Some(5));
    assert_eq!(all.index_of("77-ab-7"), None);
    assert_eq!(all.index_of("77-abc-1"), None);
    assert_eq!(all.run_id(2), "77-ab-3");
}

#[test]
fn only_the_coordinator_moves_the_view_on_to_a_later_plan() {
    let (coord, stranger) = ([9u8; 16], [5u8; 16]);
    let mut f = follow("all");
    f.trust = Trust::coordinator(coord);
    let mut live = Live::new(f);
    assert_eq!(live.state.layout.scenario, "nominal");
    let members = wire::encode(&Control::Members {
        sources: vec![[1; 16]; 10],
    });
    let third = wire::keys::RunKeys::new("77-ab-3").unwrap();
    // Anyone's sample, tokens and control on plan 3's run id: plan 1 stays.
    live.on_sample("77-ab-3", 1, Some(stranger), &[0; 8]);
    live.on_alive(&third.alive_coordinator(), true);
    let session = wire::listener::source_hex(&[2; 16]);
    live.on_alive(&third.alive_agent(2, &session), true);
    live.on_alive(&third.alive_agent(99, &session), true);
    live.on_control("77-ab-3", Some(stranger), &members);
    live.on_control("77-ab-3", None, &members);
    assert_eq!(live.state.layout.scenario, "nominal");
    // The coordinator's Members does, with the tokens heard meanwhile.
    live.on_control("77-ab-3", Some(coord), &members);
    assert_eq!(live.state.layout.scenario, "scale-up");
    let frame = live.state.frame(0.0, 0, 100);
    assert!(frame.coordinator);
    assert_eq!(frame.alive.iter().filter(|a| **a).count(), 1);
    assert!(frame.alive[1]);
    // An earlier plan's traffic, even the coordinator's, is ignored.
    live.on_control("77-ab-2", Some(coord), &members);
    live.on_control("other", Some(coord), &members);
    assert_eq!(live.state.layout.scenario, "scale-up");
    assert!(!live.all_done());
}

#[test]
fn a_monitor_starts_at_the_plan_run_json_names() {
    let coord = [9u8; 16];
    let mut f = follow("all");
    f.trust = Trust {
        coordinator: coord,
        seed: Some(("77-ab-2".into(), vec![[1; 16]; 10])),
    };
    let live = Live::new(f.clone());
    assert_eq!(live.current, 1);
    // Read again once listening, now naming plan 4: the view moves on.
    let mut live = Live::new(follow("all"));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.json");
    let info = serde_json::json!({
        "run_id": "77-ab-4",
        "coordinator_source": wire::listener::source_hex(&coord),
        "agent_sources": vec![wire::listener::source_hex(&[1; 16]); 10],
    });
    std::fs::write(&path, info.to_string()).unwrap();
    live.reseed(&path);
    assert_eq!(live.current, 3);
    assert_eq!(live.follow.trust.coordinator, coord);
}

#[test]
fn periods() {
    assert_eq!(period_for(10, Duration::ZERO), Duration::from_millis(100));
    assert_eq!(period_for(1000, Duration::ZERO), Duration::from_millis(333));
    assert_eq!(
        period_for(10, Duration::from_millis(30)),
        Duration::from_millis(300)
    );
}
