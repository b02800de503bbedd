//! The triggering-rule part of validation: `[trigger] rule` and the rules' own
//! parameters (`period`, `beta`, `theta`, `eta0`) into a `TriggerRule` and the
//! `RuleOptions` every rule can be built from by name (`--trigger`, `compare`).
//! Every parameter given is checked, whichever rule is selected, so that switching
//! rules never meets an unchecked value.

use super::raw::RawTrigger;
use super::ConfigError;
use crate::control::trigger::{RuleOptions, TriggerRule, RULE_NAMES};

/// The selected rule (default `adaptive`) and every rule's parameters.
pub(super) fn resolve_rule(raw: &RawTrigger) -> Result<(TriggerRule, RuleOptions), ConfigError> {
    let mut options = RuleOptions::default();
    if let Some(p) = raw.period {
        if p < 1 || p > i64::from(u32::MAX) {
            return Err(ConfigError::invalid(
                "trigger.period",
                format!("must be ≥ 1 (instants), found {p}"),
            ));
        }
        options.period = p as u32;
    }
    if let Some(b) = raw.beta {
        options.dynamic.beta = b;
    }
    if let Some(t) = raw.theta {
        options.dynamic.theta = t;
    }
    if let Some(e) = raw.eta0 {
        options.dynamic.eta0 = e;
    }
    for name in RULE_NAMES {
        if let Some(rule) = options.rule(name) {
            rule.check()
                .map_err(|e| ConfigError::invalid(e.field, e.message))?;
        }
    }
    let name = raw.rule.as_deref().unwrap_or("adaptive");
    let rule = options.rule(name).ok_or_else(|| {
        ConfigError::invalid(
            "trigger.rule",
            format!("no rule named {name:?} (known: {})", RULE_NAMES.join(", ")),
        )
    })?;
    Ok((rule, options))
}

#[cfg(test)]
mod tests {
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
            crate::control::TriggerRule::PeriodicEvent { period: 7 }
        );
        let s = case1_with("rule = \"dynamic\"\nbeta = 2.0\ntheta = 0.5\neta0 = 1.0").unwrap();
        assert_eq!(s.trigger_rule.name(), "dynamic");
        assert_eq!(s.trigger_options.dynamic.theta, 0.5);
    }

    #[test]
    fn bad_rules_name_their_field() {
        for (extra, field) in [
            ("period = 0", "trigger.period"),
            ("rule = \"sometimes\"", "trigger.rule"),
            ("beta = -1.0", "trigger.beta"),
            ("theta = 0.0", "trigger.theta"),
            ("eta0 = -0.5", "trigger.eta0"),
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
            crate::control::TriggerRule::Periodic { period: 4 }
        );
        assert_eq!(s.set_rule("never").unwrap_err().field(), Some("--trigger"));
    }
}
