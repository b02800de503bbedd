//! The live views apply the agents' rule: a sample moves an agent on the page only
//! if it comes from the session the coordinator bound to that agent and is newer
//! than the last one taken from it; control (`Members`) only from the coordinator's
//! session. The rule is `wire::listener::MemberGate`, the one the agents run; this
//! file only knows where a view learns the coordinator and the table from.
//!
//! `run --web` / `--foxglove`: the view is on the coordinator's own session and
//! subscribed before any agent exists, so it hears every `Members` broadcast (the
//! first before `Init`, one after each restart). `monitor`: it may attach after the
//! first broadcast, so it starts from the table in `run.json` (`agent_sources`,
//! written before every broadcast), reads it again once its subscriptions are in
//! place (closing the window between the two) and follows the broadcasts from then
//! on.

use wire::listener::{parse_source_hex, MemberGate, Refused};
use wire::members::{SourceId, Verdict};
use wire::{Control, SampleMsg};

/// Whom a view trusts: the coordinator's session, and a table to start from.
#[derive(Debug, Clone, Default)]
pub struct Trust {
    pub coordinator: SourceId,
    /// (run id, the session of each agent) as `run.json` held them at attach.
    pub seed: Option<(String, Vec<SourceId>)>,
}

impl Trust {
    /// The coordinator's own session (`run --web`, `run --foxglove`).
    pub fn coordinator(coordinator: SourceId) -> Trust {
        Trust {
            coordinator,
            seed: None,
        }
    }

    /// From a `run.json`: `coordinator_source`, and `agent_sources` for its `run_id`
    /// if they are there. `None` without a valid `coordinator_source`.
    pub fn of_run_json(info: &serde_json::Value) -> Option<Trust> {
        let coordinator = parse_source_hex(info["coordinator_source"].as_str()?)?;
        let sources: Option<Vec<SourceId>> = info["agent_sources"]
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|v| v.as_str().and_then(parse_source_hex))
                    .collect()
            })
            .unwrap_or(None);
        let seed = match (info["run_id"].as_str(), sources) {
            (Some(run), Some(s)) if !s.is_empty() => Some((run.to_owned(), s)),
            _ => None,
        };
        Some(Trust { coordinator, seed })
    }
}

/// One view's gate over every agent of the plan it shows.
#[derive(Debug, Clone)]
pub struct ViewGate {
    trust: Trust,
    gate: MemberGate,
}

impl ViewGate {
    /// The gate of plan `run` (its run id) of an `n`-agent swarm.
    pub fn new(trust: Trust, run: &str, n: usize) -> ViewGate {
        let mut g = ViewGate {
            gate: MemberGate::for_all(trust.coordinator, n),
            trust,
        };
        g.new_plan(run, n);
        g
    }

    /// A new plan: nobody is a member until told (or the seed is this plan's).
    pub fn new_plan(&mut self, run: &str, n: usize) {
        self.gate = MemberGate::for_all(self.trust.coordinator, n);
        if let Some((seed_run, sources)) = &self.trust.seed {
            if seed_run == run {
                self.gate.apply_members(sources);
            }
        }
    }

    /// A newer word on whom to trust (`run.json` read again once the view's
    /// subscriptions are in place: a `Members` broadcast before them is in the file,
    /// which is written before each broadcast): its table applied if it is of plan
    /// `run`, what was taken so far kept.
    pub fn reseed(&mut self, trust: Trust, run: &str) {
        if let Some((seed_run, sources)) = &trust.seed {
            if seed_run == run {
                self.gate.apply_members(sources);
            }
        }
        self.trust = trust;
    }

    /// A broadcast control message from session `from`: `Members` is applied here
    /// (`Ok(None)`), what else the coordinator sent is returned, anyone else's or a
    /// malformed one is refused.
    pub fn control(
        &mut self,
        from: Option<SourceId>,
        bytes: &[u8],
    ) -> Result<Option<Control>, Refused> {
        let r = self.gate.control(from, bytes);
        match &r {
            Err(Refused::Foreign) => {
                tracing::debug!("live view: ignored a control message from another session")
            }
            Err(Refused::Malformed(e)) => {
                tracing::debug!("live view: ignored a malformed control message: {e}")
            }
            Ok(_) => {}
        }
        r
    }

    /// Whether agent `id`'s (1-based) sample `msg` from session `from` may move it.
    pub fn admit(&mut self, id: usize, from: Option<SourceId>, msg: &SampleMsg) -> bool {
        let Some(pos) = id.checked_sub(1) else {
            return false;
        };
        self.gate.admit(pos, from, msg) == Verdict::Accept
    }

    /// Samples rejected so far in this plan (foreign, stale).
    pub fn rejected(&self) -> (u64, u64) {
        (
            self.gate.gate.rejected.foreign,
            self.gate.gate.rejected.stale,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wire::encode;
    use wire::listener::source_hex;

    const COORD: SourceId = [9; 16];

    fn sample(agent: u32, initial: bool, events: u64, instant: u64) -> SampleMsg {
        SampleMsg {
            agent,
            instant,
            initial,
            events,
            sent_unix_ns: 0,
            state: vec![0.0, 0.0],
            comp: vec![],
        }
    }

    #[test]
    fn only_the_coordinators_table_and_only_for_its_plan() {
        let (a, b) = ([1; 16], [2; 16]);
        let mut g = ViewGate::new(Trust::coordinator(COORD), "r", 2);
        // Before Members, nobody.
        assert!(!g.admit(1, Some(a), &sample(1, true, 0, 0)));
        let members = encode(&Control::Members {
            sources: vec![a, b],
        });
        assert!(g.control(Some(a), &members).is_err());
        assert!(!g.admit(1, Some(a), &sample(1, true, 0, 0)));
        assert!(matches!(g.control(Some(COORD), &members), Ok(None)));
        assert!(g.admit(1, Some(a), &sample(1, true, 0, 0)));
        assert!(
            !g.admit(1, Some(b), &sample(1, false, 1, 3)),
            "b is agent 2"
        );
        assert!(!g.admit(1, Some(a), &sample(1, true, 0, 0)), "a replay");
        assert!(!g.admit(0, Some(a), &sample(1, true, 0, 0)));
        assert!(!g.admit(3, Some(a), &sample(3, true, 0, 0)));
        assert_eq!(g.rejected(), (4, 1));
        assert!(matches!(
            g.control(Some(COORD), &encode(&Control::Stop)),
            Ok(Some(Control::Stop))
        ));
        // A newer table from run.json, keeping what was taken.
        let c = [3; 16];
        let newer = Trust {
            coordinator: COORD,
            seed: Some(("r".into(), vec![c, b])),
        };
        g.reseed(newer.clone(), "r-1");
        assert!(
            !g.admit(1, Some(c), &sample(1, false, 1, 3)),
            "not this plan's"
        );
        g.reseed(newer, "r");
        assert!(!g.admit(1, Some(c), &sample(1, true, 0, 0)), "still stale");
        assert!(g.admit(1, Some(c), &sample(1, false, 1, 3)));
        // The next plan starts with nobody again.
        g.new_plan("r-2", 2);
        assert!(!g.admit(2, Some(b), &sample(2, true, 0, 0)));
    }

    #[test]
    fn a_monitor_starts_from_run_json() {
        let (a, b) = ([1; 16], [2; 16]);
        let info = serde_json::json!({
            "run_id": "r-2",
            "coordinator_source": source_hex(&COORD),
            "agent_sources": [source_hex(&a), source_hex(&b)],
        });
        let trust = Trust::of_run_json(&info).expect("trust");
        assert_eq!(trust.coordinator, COORD);
        let mut g = ViewGate::new(trust.clone(), "r-1", 2);
        assert!(
            !g.admit(2, Some(b), &sample(2, true, 0, 0)),
            "not this plan's"
        );
        let mut g = ViewGate::new(trust, "r-2", 2);
        assert!(g.admit(2, Some(b), &sample(2, true, 0, 0)));
        assert!(Trust::of_run_json(&serde_json::json!({"run_id": "r"})).is_none());
        let bad = serde_json::json!({
            "run_id": "r",
            "coordinator_source": source_hex(&COORD),
            "agent_sources": ["nothex"],
        });
        assert!(Trust::of_run_json(&bad).expect("trust").seed.is_none());
    }
}
