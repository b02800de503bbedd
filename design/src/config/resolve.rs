//! Validation: raw TOML structs in, a [`Swarm`] out, or the first error with its field.

use std::collections::HashSet;

use nalgebra::DMatrix;

use super::draw::draw_states;
use super::parse::{matrix, vector};
use super::raw::{RawConfig, RawTriggerParams};
use super::scenarios::{resolve_maneuvers, resolve_scenarios};
use super::{
    AdaptiveInit, ConfigError, InitialDraw, InitialState, Role, Scheme, Swarm, System,
    TriggerParams,
};
use crate::compensation::Compensation;
use crate::riccati as design;
use crate::stress;

type Result<T> = std::result::Result<T, ConfigError>;

/// Default range of the random initial state components (Case 1 and 2 of the paper:
/// "the initial states are chosen randomly").
const DEFAULT_RANGE: (f64, f64) = (-5.0, 5.0);
const DEFAULT_SEED: u64 = 1;

/// Validates a raw configuration into a [`Swarm`].
pub fn resolve(raw: RawConfig, default_name: &str) -> Result<Swarm> {
    let name = raw.name.clone().unwrap_or_else(|| default_name.to_owned());
    let system = resolve_system(&raw)?;
    let d = system.dim();
    let scheme = if system.c.is_some() {
        Scheme::Output
    } else {
        Scheme::State
    };

    // --- formation -------------------------------------------------------------
    let nominal = matrix("formation.nominal", &raw.formation.nominal, None, Some(d))?;
    let n = nominal.nrows();
    if n < 2 {
        return Err(ConfigError::invalid(
            "formation.nominal",
            format!("a formation needs at least 2 agents, found {n}"),
        ));
    }
    let roles = resolve_leaders(&raw.formation.leaders, n)?;
    let edges = resolve_edges(&raw.formation.edges, n)?;
    let position_components = resolve_position_components(&raw, &nominal)?;
    let leaders: Vec<usize> = (0..n).filter(|&i| roles[i] == Role::Leader).collect();
    let positions = nominal.select_columns(position_components.iter());

    stress::check_leaders_span(&positions, &leaders)
        .map_err(|e| ConfigError::invalid("formation.leaders", e.to_string()))?;
    let stress = super::stress::resolve_stress(&raw.formation, &positions, &edges, &leaders)?;

    // --- trigger, adaptive, simulation -----------------------------------------
    let trigger_leader = trigger_params("trigger.leader", &raw.trigger.leader)?;
    let trigger_follower = trigger_params("trigger.follower", &raw.trigger.follower)?;
    let (trigger_rule, trigger_params) = super::rule::resolve_rule(&raw.trigger)?;
    let adaptive = resolve_adaptive(&raw)?;
    let plant = super::plant::resolve_plant(raw.plant.as_ref(), &system)?;
    let dt = positive("simulation.dt", raw.simulation.dt)?;
    let duration = positive("simulation.duration", raw.simulation.duration)?;
    let steps_f = duration / dt;
    let steps = steps_f.round();
    if (steps - steps_f).abs() > 1e-6 * steps_f.max(1.0) || !(1.0..=1e9).contains(&steps) {
        return Err(ConfigError::invalid(
            "simulation.duration",
            format!("{duration} s is not a whole number (≥ 1) of steps of dt = {dt} s"),
        ));
    }
    let steps = steps as usize;
    let (initial, initial_draw) = resolve_initial(&raw, n, d)?;

    // --- scenarios and maneuvers -------------------------------------------------
    let scenarios = resolve_scenarios(&raw, &nominal, &roles, &system.compensation)?;
    let maneuvers = resolve_maneuvers(&raw, &scenarios)?;
    let (stress, stress_scale) = super::stress::resolve_scale(
        &raw.formation,
        stress,
        &super::stress::ScaleInputs {
            roles: &roles,
            scenarios: &scenarios,
            maneuvers: &maneuvers,
            compensation: &system.compensation,
            d0: adaptive.d0,
            dt,
        },
    )?;
    let neighbours = super::stress::neighbours_of(&stress, &edges, &roles);
    let network = super::Network::resolve(raw.network.as_ref(), n)?;
    let recovery = super::Recovery::resolve(raw.recovery.as_ref())?;
    let placement = super::Placement::resolve(raw.placement.as_ref(), n)?;

    Ok(Swarm {
        name,
        description: raw.description.clone(),
        scheme,
        system,
        n,
        roles,
        nominal,
        position_components,
        edges,
        stress,
        stress_scale,
        neighbours,
        trigger_leader,
        trigger_follower,
        trigger_rule,
        trigger_params,
        adaptive,
        plant,
        dt,
        duration,
        steps,
        initial,
        initial_draw,
        scenarios,
        maneuvers,
        network,
        recovery,
        placement,
    })
}

fn resolve_system(raw: &RawConfig) -> Result<System> {
    let s = &raw.system;
    let a = matrix("system.A", &s.a, None, None)?;
    let d = a.nrows();
    if a.ncols() != d {
        return Err(ConfigError::invalid(
            "system.A",
            format!("must be square, found {}×{}", a.nrows(), a.ncols()),
        ));
    }
    let b = matrix("system.B", &s.b, Some(d), None)?;
    let r1 = matrix("system.R1", &s.r1, Some(d), Some(d))?;
    let (p_care, k_gain) = design::state_feedback(&a, &b, &r1).map_err(|e| {
        let field = match e {
            design::RiccatiError::NotSymmetricPositiveDefinite { .. } => "system.R1",
            _ => "system.B",
        };
        ConfigError::invalid(field, e.to_string())
    })?;
    let (c, r2, q_care, f_gain) = match (&s.c, &s.r2) {
        (None, None) => (None, None, None, None),
        (None, Some(_)) => {
            return Err(ConfigError::invalid(
                "system.R2",
                "R2 weighs the observer, which runs only when C is given",
            ))
        }
        (Some(_), None) => {
            return Err(ConfigError::invalid(
                "system.R2",
                "missing: the output-based scheme (C given) needs the observer weight R2",
            ))
        }
        (Some(c), Some(r2)) => {
            let c = matrix("system.C", c, None, Some(d))?;
            let r2 = matrix("system.R2", r2, Some(d), Some(d))?;
            let (q, f) = design::observer_gain(&a, &c, &r2).map_err(|e| {
                let field = match e {
                    design::RiccatiError::NotSymmetricPositiveDefinite { .. } => "system.R2",
                    _ => "system.C",
                };
                ConfigError::invalid(field, e.to_string())
            })?;
            (Some(c), Some(r2), Some(q), Some(f))
        }
    };
    let compensation = Compensation::new(&a, &b, &k_gain)
        .map_err(|e| ConfigError::invalid("system.B", e.to_string()))?;
    Ok(System {
        a,
        b,
        c,
        r1,
        r2,
        p_care,
        k_gain,
        q_care,
        f_gain,
        compensation,
    })
}

fn positive(field: &str, x: f64) -> Result<f64> {
    if !x.is_finite() {
        return Err(ConfigError::invalid(
            field,
            format!("{x} is not a finite number"),
        ));
    }
    if x <= 0.0 {
        return Err(ConfigError::invalid(
            field,
            format!("must be > 0, found {x}"),
        ));
    }
    Ok(x)
}

/// A 1-based agent id from the file, as a 0-based index.
fn agent_index(field: &str, id: i64, n: usize) -> Result<usize> {
    if id < 1 || id as u64 > n as u64 {
        return Err(ConfigError::invalid(
            field,
            format!("agent {id} does not exist (agents are 1..={n})"),
        ));
    }
    Ok((id - 1) as usize)
}

fn resolve_leaders(ids: &[i64], n: usize) -> Result<Vec<Role>> {
    let mut roles = vec![Role::Follower; n];
    for (k, &id) in ids.iter().enumerate() {
        let field = format!("formation.leaders[{k}]");
        let i = agent_index(&field, id, n)?;
        if roles[i] == Role::Leader {
            return Err(ConfigError::invalid(
                field,
                format!("agent {id} is listed twice"),
            ));
        }
        roles[i] = Role::Leader;
    }
    if ids.is_empty() {
        return Err(ConfigError::invalid(
            "formation.leaders",
            "no leaders: Assumption 1 needs leaders that affinely span the space",
        ));
    }
    if ids.len() == n {
        return Err(ConfigError::invalid(
            "formation.leaders",
            "every agent is a leader: at least one follower is needed",
        ));
    }
    Ok(roles)
}

fn resolve_edges(raw: &[Vec<i64>], n: usize) -> Result<Vec<(usize, usize)>> {
    let mut seen = HashSet::new();
    let mut edges = Vec::with_capacity(raw.len());
    for (k, pair) in raw.iter().enumerate() {
        let field = format!("formation.edges[{k}]");
        if pair.len() != 2 {
            return Err(ConfigError::invalid(
                field,
                format!("an edge is a pair [i, j], found {} entries", pair.len()),
            ));
        }
        let i = agent_index(&field, pair[0], n)?;
        let j = agent_index(&field, pair[1], n)?;
        if i == j {
            return Err(ConfigError::invalid(
                field,
                format!("self-loop on agent {}", pair[0]),
            ));
        }
        if !seen.insert((i.min(j), i.max(j))) {
            return Err(ConfigError::invalid(
                field,
                format!("edge ({}, {}) is listed twice", pair[0], pair[1]),
            ));
        }
        edges.push((i, j));
    }
    if edges.is_empty() {
        return Err(ConfigError::invalid(
            "formation.edges",
            "the graph has no edges",
        ));
    }
    Ok(edges)
}

fn resolve_position_components(raw: &RawConfig, nominal: &DMatrix<f64>) -> Result<Vec<usize>> {
    let d = nominal.ncols();
    let comps: Vec<usize> = match &raw.formation.position_components {
        Some(list) => {
            let mut out = Vec::new();
            for (k, &c) in list.iter().enumerate() {
                let field = format!("formation.position_components[{k}]");
                if c < 0 || c as u64 >= d as u64 {
                    return Err(ConfigError::invalid(
                        field,
                        format!("component {c} does not exist (0..{d})"),
                    ));
                }
                if out.contains(&(c as usize)) {
                    return Err(ConfigError::invalid(
                        field,
                        format!("component {c} is listed twice"),
                    ));
                }
                out.push(c as usize);
            }
            out.sort_unstable();
            out
        }
        None => (0..d)
            .filter(|&j| nominal.column(j).iter().any(|x| *x != 0.0))
            .collect(),
    };
    if comps.is_empty() {
        return Err(ConfigError::invalid(
            "formation.nominal",
            "every component of the nominal configuration is zero",
        ));
    }
    Ok(comps)
}

fn trigger_params(field: &str, raw: &RawTriggerParams) -> Result<TriggerParams> {
    Ok(TriggerParams {
        mu: positive(&format!("{field}.mu"), raw.mu)?,
        varpi: positive(&format!("{field}.varpi"), raw.varpi)?,
    })
}

fn resolve_adaptive(raw: &RawConfig) -> Result<AdaptiveInit> {
    let a = &raw.adaptive;
    let d0 = positive("adaptive.d0", a.d0)?;
    if d0 <= 1.0 {
        return Err(ConfigError::invalid(
            "adaptive.d0",
            format!("dᵢ(0) must be > 1 (eq. (3)), found {d0}"),
        ));
    }
    Ok(AdaptiveInit {
        gamma0: positive("adaptive.gamma0", a.gamma0)?,
        varphi0: positive("adaptive.varphi0", a.varphi0)?,
        phi0: positive("adaptive.phi0", a.phi0)?,
        d0,
    })
}

fn resolve_initial(
    raw: &RawConfig,
    n: usize,
    d: usize,
) -> Result<(Vec<InitialState>, Option<InitialDraw>)> {
    let init = raw.initial.clone().unwrap_or(super::raw::RawInitial {
        seed: None,
        range: None,
        states: None,
        observer: None,
    });
    let mut draw = None;
    let states = match &init.states {
        Some(rows) => matrix("initial.states", rows, Some(n), Some(d))?,
        None => {
            let (lo, hi) = match &init.range {
                None => DEFAULT_RANGE,
                Some(r) => {
                    let v = vector("initial.range", r, 2)?;
                    if v[0] >= v[1] {
                        return Err(ConfigError::invalid(
                            "initial.range",
                            format!("low must be below high, found [{}, {}]", v[0], v[1]),
                        ));
                    }
                    (v[0], v[1])
                }
            };
            let seed = init.seed.unwrap_or(DEFAULT_SEED);
            draw = Some(InitialDraw {
                seed,
                range: (lo, hi),
            });
            draw_states(n, d, seed, (lo, hi))
        }
    };
    let observer = match &init.observer {
        Some(rows) => matrix("initial.observer", rows, Some(n), Some(d))?,
        None => DMatrix::zeros(n, d),
    };
    let initial = (0..n)
        .map(|i| InitialState {
            p: states.row(i).transpose(),
            z: observer.row(i).transpose(),
        })
        .collect();
    Ok((initial, draw))
}
