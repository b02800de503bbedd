//! Validation of the target transformations: every `[[scenario]]` (Γ, b, the targets
//! Γaᵢ + b, each leader's target reachable by Remark 3, the paper's counts) and every
//! `[[maneuver]]` (a chain of scenario names). Split from `resolve.rs`, which
//! validates the swarm itself.

use std::collections::HashSet;

use nalgebra::{DMatrix, DVector};

use super::parse::{fmt_vec, matrix, vector};
use super::raw::RawConfig;
use super::{ConfigError, Maneuver, Role, Scenario};
use crate::compensation::Compensation;

type Result<T> = std::result::Result<T, ConfigError>;

pub(super) fn resolve_scenarios(
    raw: &RawConfig,
    nominal: &DMatrix<f64>,
    roles: &[Role],
    compensation: &Compensation,
) -> Result<Vec<Scenario>> {
    let d = nominal.ncols();
    let n = nominal.nrows();
    if raw.scenarios.is_empty() {
        return Err(ConfigError::invalid(
            "scenario",
            "at least one [[scenario]] (a target transformation Γ, b) is needed",
        ));
    }
    let mut names = HashSet::new();
    let mut out = Vec::with_capacity(raw.scenarios.len());
    for (k, s) in raw.scenarios.iter().enumerate() {
        let owner = format!("scenario[{k}]");
        if s.name.trim().is_empty() || s.name.contains(',') || s.name == "all" {
            return Err(ConfigError::invalid(
                format!("{owner}.name"),
                format!(
                    "{:?} is not a usable name (non-empty, no commas, not \"all\")",
                    s.name
                ),
            ));
        }
        if !names.insert(s.name.clone()) {
            return Err(ConfigError::invalid(
                format!("{owner}.name"),
                format!("scenario {:?} is defined twice", s.name),
            ));
        }
        let owner = format!("scenario[{k}] ({})", s.name);
        let gamma = matrix(&format!("{owner}.Gamma"), &s.gamma, Some(d), Some(d))?;
        let b = vector(&format!("{owner}.b"), &s.b, d)?;
        let targets: Vec<DVector<f64>> = (0..n)
            .map(|i| &gamma * nominal.row(i).transpose() + &b)
            .collect();
        for i in 0..n {
            if roles[i] == Role::Leader {
                compensation.v_for(&targets[i]).map_err(|e| {
                    ConfigError::invalid(
                        owner.clone(),
                        format!(
                            "leader {}: target p* = {} cannot be held: {e}",
                            i + 1,
                            fmt_vec(&targets[i])
                        ),
                    )
                })?;
            }
        }
        let paper_events = match &s.paper_events {
            None => None,
            Some(list) => {
                let field = format!("{owner}.paper_events");
                if list.len() != n {
                    return Err(ConfigError::invalid(
                        field,
                        format!("must list one count per agent ({n}), found {}", list.len()),
                    ));
                }
                let mut counts = Vec::with_capacity(n);
                for (i, &c) in list.iter().enumerate() {
                    if c < 0 || c > u32::MAX as i64 {
                        return Err(ConfigError::invalid(
                            format!("{field}[{i}]"),
                            format!("{c} is not an event count"),
                        ));
                    }
                    counts.push(c as u32);
                }
                Some(counts)
            }
        };
        out.push(Scenario {
            name: s.name.clone(),
            description: s.description.clone(),
            gamma,
            b,
            targets,
            paper_events,
        });
    }
    Ok(out)
}

pub(super) fn resolve_maneuvers(raw: &RawConfig, scenarios: &[Scenario]) -> Result<Vec<Maneuver>> {
    let mut out: Vec<Maneuver> = Vec::new();
    for (k, m) in raw.maneuvers.iter().enumerate() {
        let owner = format!("maneuver[{k}]");
        if m.name.trim().is_empty()
            || m.name.contains(',')
            || m.name == "all"
            || scenarios.iter().any(|s| s.name == m.name)
            || out.iter().any(|o| o.name == m.name)
        {
            return Err(ConfigError::invalid(
                format!("{owner}.name"),
                format!(
                    "{:?} must be non-empty, without commas, not \"all\" and unlike any scenario or other maneuver",
                    m.name
                ),
            ));
        }
        if m.sequence.is_empty() {
            return Err(ConfigError::invalid(
                format!("{owner}.sequence"),
                "must name at least one scenario",
            ));
        }
        let mut seq = Vec::with_capacity(m.sequence.len());
        for (j, name) in m.sequence.iter().enumerate() {
            let idx = scenarios
                .iter()
                .position(|s| &s.name == name)
                .ok_or_else(|| {
                    ConfigError::invalid(
                        format!("{owner}.sequence[{j}]"),
                        format!("no scenario named {name:?}"),
                    )
                })?;
            seq.push(idx);
        }
        out.push(Maneuver {
            name: m.name.clone(),
            sequence: seq,
        });
    }
    Ok(out)
}
