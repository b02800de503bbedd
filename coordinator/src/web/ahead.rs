//! What a live view heard of a later plan before its coordinator began it: the
//! liveliness tokens of that plan's run id, kept until the view switches to it.
//!
//! Why this exists: the view moves on to a later plan only when the coordinator's
//! own session says so (its `Members` broadcast on the plan's control key, or
//! `run.json`), never on a sample or a token anyone can put on that run id. The
//! plan's liveliness tokens (the coordinator's and its agents') may come first,
//! from other sessions; they are kept here, bounded by the plans and agents the view
//! knows, and applied when the plan is shown.

use std::collections::BTreeMap;

/// Liveliness heard for the plans after the one shown.
#[derive(Debug, Default)]
pub struct Ahead {
    /// Per plan index: the coordinator's token, then each agent's (1-based).
    plans: BTreeMap<usize, Heard>,
}

/// The last word heard on each token of one plan.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Heard {
    pub coordinator: Option<bool>,
    pub agents: BTreeMap<usize, bool>,
}

impl Ahead {
    /// The coordinator's token of plan `plan` went up or down.
    pub fn coordinator(&mut self, plan: usize, up: bool) {
        self.plans.entry(plan).or_default().coordinator = Some(up);
    }

    /// Agent `id`'s token of plan `plan` went up or down (ids beyond the swarm's
    /// `n` are not kept).
    pub fn agent(&mut self, plan: usize, id: usize, n: usize, up: bool) {
        if (1..=n).contains(&id) {
            self.plans.entry(plan).or_default().agents.insert(id, up);
        }
    }

    /// What was heard of plan `plan`, forgetting it and every plan before it.
    pub fn take(&mut self, plan: usize) -> Heard {
        let later = self.plans.split_off(&(plan + 1));
        let heard = self.plans.remove(&plan).unwrap_or_default();
        self.plans = later;
        heard
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_last_word_per_plan_and_forgets_the_passed() {
        let mut a = Ahead::default();
        a.coordinator(2, true);
        a.agent(2, 3, 10, true);
        a.agent(2, 3, 10, false);
        a.agent(2, 11, 10, true);
        a.agent(1, 1, 10, true);
        a.coordinator(4, true);
        let two = a.take(2);
        assert_eq!(two.coordinator, Some(true));
        assert_eq!(two.agents, BTreeMap::from([(3, false)]));
        assert_eq!(a.take(1), Heard::default(), "passed plans are forgotten");
        assert_eq!(a.take(4).coordinator, Some(true));
        assert_eq!(a.take(4), Heard::default());
    }
}
