//! The triggering-rule part of validation: `[trigger] rule` and the rules' own
//! parameters (`period`, `beta`, `theta`, `eta0`, whatever the registry declares)
//! into a `TriggerRule` and the parameters every rule can be built from by name
//! (`--trigger`, `compare`). Every parameter given is checked, whichever rule is
//! selected, so that switching rules never meets an unchecked value.

use control::trigger::{self, Params, TriggerRule};

use super::raw::RawTrigger;
use super::ConfigError;

/// The selected rule (default `adaptive`) and the table's rule parameters.
pub(super) fn resolve_rule(raw: &RawTrigger) -> Result<(TriggerRule, Params), ConfigError> {
    let params = super::params::read(
        "trigger",
        &["rule", "leader", "follower"],
        &raw.params,
        &trigger::all_params(),
    )?;
    for name in trigger::names() {
        TriggerRule::build(name, &params).map_err(|e| ConfigError::invalid(e.field, e.message))?;
    }
    let name = raw.rule.as_deref().unwrap_or("adaptive");
    let rule =
        TriggerRule::build(name, &params).map_err(|e| ConfigError::invalid(e.field, e.message))?;
    Ok((rule, params))
}

#[cfg(test)]
mod tests {
    use control::trigger::{Periodic, PeriodicEvent, TriggerRule};

    use crate::config::Swarm;

    fn case1_with(trigger_extra: &str) -> Result<Swarm, crate::config::ConfigError> {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/case1-state.toml");
        let text = std::fs::read_to_string(path).unwrap();
        let text = text.replacen("[trigger]\n", &format!("[trigger]\n{trigger_extra}\n"), 1);
        Swarm::from_toml(&text, "case1")
    }

    #[test]
    fn the_default_rule_is_adaptive() {
        let s = case1_with("").unwrap();
        assert_eq!(s.trigger_rule.name(), "adaptive");
    }

    #[test]
    fn a_rule_and_its_parameters_are_read() {
        let s = case1_with("rule = \"periodic-event\"\nperiod = 7").unwrap();
        assert_eq!(
            s.trigger_rule,
            TriggerRule::PeriodicEvent(PeriodicEvent { period: 7 })
        );
        let s = case1_with("rule = \"dynamic\"\nbeta = 2.0\ntheta = 0.5\neta0 = 1.0").unwrap();
        assert_eq!(s.trigger_rule.name(), "dynamic");
        assert!(s.trigger_rule.params().contains(&("theta".to_owned(), 0.5)));
    }

    #[test]
    fn bad_rules_name_their_field() {
        for (extra, field) in [
            ("period = 0", "trigger.period"),
            ("rule = \"sometimes\"", "trigger.rule"),
            ("beta = -1.0", "trigger.beta"),
            ("theta = 0.0", "trigger.theta"),
            ("eta0 = -0.5", "trigger.eta0"),
            ("period = \"ten\"", "trigger.period"),
        ] {
            let e = case1_with(extra).unwrap_err();
            assert_eq!(e.field(), Some(field), "{extra}: {e}");
        }
        let e = case1_with("period = 0").unwrap_err();
        assert!(
            e.to_string().starts_with("trigger.period: must be ≥ 1"),
            "{e}"
        );
        // Unknown fields stay errors.
        let e = case1_with("perod = 3").unwrap_err();
        assert!(e.to_string().contains("perod"), "{e}");
    }

    #[test]
    fn set_rule_switches_and_rejects_unknown_names() {
        let mut s = case1_with("period = 4").unwrap();
        s.set_rule("periodic").unwrap();
        assert_eq!(
            s.trigger_rule,
            TriggerRule::Periodic(Periodic { period: 4 })
        );
        assert_eq!(s.set_rule("never").unwrap_err().field(), Some("--trigger"));
    }
}
