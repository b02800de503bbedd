//! The formation's stress from the scenario file: an explicit matrix (`formation.stress`),
//! explicit edge weights (`formation.stress_weights`) or a design (`formation.stress_method`),
//! and the neighbour lists built from it.
//!
//! Why this exists: `resolve.rs` is long already, and these three fields interact (at most
//! one way of giving the stress; `stress_method` only applies when the stress is designed,
//! so giving it together with an explicit stress is an error rather than silently ignored).

use nalgebra::{DMatrix, DVector};

use super::raw::{RawFormation, RawScale};
use control::law::Neighbour;

use super::{ConfigError, Maneuver, Role, Scenario};
use crate::compensation::Compensation;
use crate::scale::{self, ScaleAnalysis};
use crate::stress::{self, StressDesign, StressMethod};

type Result<T> = std::result::Result<T, ConfigError>;

/// The stress of the formation (positions = the position components of the nominal
/// configuration, 0-based edges as in the file, 0-based leaders ascending).
pub(super) fn resolve_stress(
    raw: &RawFormation,
    positions: &DMatrix<f64>,
    edges: &[(usize, usize)],
    leaders: &[usize],
) -> Result<StressDesign> {
    let n = positions.nrows();
    let explicit = match (&raw.stress, &raw.stress_weights) {
        (Some(_), Some(_)) => {
            return Err(ConfigError::invalid(
                "formation.stress_weights",
                "give the stress either as formation.stress (the matrix) or as \
                 formation.stress_weights (one weight per edge), not both",
            ))
        }
        (None, None) => false,
        _ => true,
    };
    if explicit && raw.stress_method.is_some() {
        return Err(ConfigError::invalid(
            "formation.stress_method",
            "only applies when the stress is designed; remove it, or remove the explicit \
             formation.stress / formation.stress_weights",
        ));
    }
    if let Some(rows) = &raw.stress {
        let omega = super::parse::matrix("formation.stress", rows, Some(n), Some(n))?;
        return stress::check_stress(&omega, positions, edges, leaders)
            .map_err(|e| stress_error("formation.stress", e));
    }
    if let Some(weights) = &raw.stress_weights {
        if weights.len() != edges.len() {
            return Err(ConfigError::invalid(
                "formation.stress_weights",
                format!(
                    "has {} entries but formation.edges has {}",
                    weights.len(),
                    edges.len()
                ),
            ));
        }
        if let Some(k) = weights.iter().position(|w| !w.is_finite()) {
            return Err(ConfigError::invalid(
                format!("formation.stress_weights[{k}]"),
                format!("{} is not a finite number", weights[k]),
            ));
        }
        return stress::check_stress_weights(weights, positions, edges, leaders)
            .map_err(|e| stress_error("formation.stress_weights", e));
    }
    let method = match raw.stress_method.as_deref() {
        None => StressMethod::Auto,
        Some(name) => StressMethod::named(name).ok_or_else(|| {
            ConfigError::invalid(
                "formation.stress_method",
                format!(
                    "{name:?} is not a stress method (expected one of: {})",
                    stress::method_names().join(", ")
                ),
            )
        })?,
    };
    stress::design_stress_with(method, positions, edges, leaders)
        .map_err(|e| stress_error("formation.edges", e))
}

/// `formation.stress_scale` read: `Some(s)` for a number, `None` for `"auto"`. Without
/// the field: "auto" for a designed stress, 1 for an explicit one.
fn given_scale(raw: &RawFormation) -> Result<Option<f64>> {
    let explicit = raw.stress.is_some() || raw.stress_weights.is_some();
    match &raw.stress_scale {
        None if explicit => Ok(Some(1.0)),
        None => Ok(None),
        Some(RawScale::Word(w)) if w == "auto" => Ok(None),
        Some(RawScale::Word(w)) => Err(ConfigError::invalid(
            "formation.stress_scale",
            format!("{w:?} is neither \"auto\" nor a number"),
        )),
        Some(RawScale::Number(s)) if s.is_finite() && *s > 0.0 => Ok(Some(*s)),
        Some(RawScale::Number(s)) => Err(ConfigError::invalid(
            "formation.stress_scale",
            format!("{s} is not a positive number"),
        )),
    }
}

/// The growth estimate G of `design::scale` over every scenario on its own (from
/// y = 0) and every maneuver (one target change per segment), on the unscaled stress.
fn growth(
    stress: &StressDesign,
    roles: &[Role],
    scenarios: &[Scenario],
    maneuvers: &[Maneuver],
    compensation: &Compensation,
    d0: f64,
) -> Result<f64> {
    let n = roles.len();
    // vⱼ of every leader for every scenario (zeros for followers).
    let mut v: Vec<Vec<DVector<f64>>> = Vec::with_capacity(scenarios.len());
    for s in scenarios {
        let mut row = Vec::with_capacity(n);
        for (i, role) in roles.iter().enumerate() {
            row.push(match role {
                Role::Leader => compensation.v_for(&s.targets[i]).map_err(|e| {
                    ConfigError::invalid(format!("scenario {}", s.name), e.to_string())
                })?,
                Role::Follower => DVector::zeros(0),
            });
        }
        v.push(row);
    }
    // Per follower, its edges to leaders: (leader, wᵢⱼ).
    let mut to_leaders: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for (&(i, j), &w) in stress.edges().iter().zip(&stress.weights) {
        if roles[i] == Role::Follower && roles[j] == Role::Leader {
            to_leaders[i].push((j, w));
        }
        if roles[j] == Role::Follower && roles[i] == Role::Leader {
            to_leaders[j].push((i, w));
        }
    }
    #[allow(clippy::type_complexity)]
    let change = |dv: &dyn Fn(usize) -> DVector<f64>| -> f64 {
        (0..n)
            .filter(|&i| roles[i] == Role::Follower && !to_leaders[i].is_empty())
            .map(|i| {
                let owned: Vec<(f64, DVector<f64>)> =
                    to_leaders[i].iter().map(|&(j, w)| (w, dv(j))).collect();
                let terms: Vec<(f64, &DVector<f64>)> = owned.iter().map(|(w, x)| (*w, x)).collect();
                scale::follower_growth(&terms, stress.diagonal()[i], d0)
            })
            .fold(0.0, f64::max)
    };
    let mut g = 0.0_f64;
    for row in &v {
        g = g.max(change(&|j| row[j].clone()));
    }
    for m in maneuvers {
        let mut total = change(&|j| v[m.sequence[0]][j].clone());
        for w in m.sequence.windows(2) {
            total += change(&|j| &v[w[1]][j] - &v[w[0]][j]);
        }
        g = g.max(total);
    }
    Ok(g)
}

/// What the scale of the stress depends on besides the stress itself.
pub(super) struct ScaleInputs<'a> {
    pub roles: &'a [Role],
    pub scenarios: &'a [Scenario],
    pub maneuvers: &'a [Maneuver],
    pub compensation: &'a Compensation,
    pub d0: f64,
    pub dt: f64,
}

/// Chooses (`"auto"`) or checks (a number) the stress's scale (`design::scale`) and
/// returns the scaled stress with the analysis. A scale of exactly 1 leaves every bit
/// of the stress as designed or given.
pub(super) fn resolve_scale(
    raw: &RawFormation,
    stress: StressDesign,
    x: &ScaleInputs<'_>,
) -> Result<(StressDesign, ScaleAnalysis)> {
    let given = given_scale(raw)?;
    let g = growth(
        &stress,
        x.roles,
        x.scenarios,
        x.maneuvers,
        x.compensation,
        x.d0,
    )?;
    let lambda_max = stress.omega_ff_max().unwrap_or(0.0);
    let analysis = scale::analyse(given, x.dt, lambda_max, x.d0, g);
    let scaled = if analysis.scale == 1.0 {
        stress
    } else {
        stress.scaled(analysis.scale)
    };
    Ok((scaled, analysis))
}

fn stress_error(field: &str, e: stress::StressError) -> ConfigError {
    ConfigError::invalid(field, e.to_string())
}

/// Neighbour lists in ascending index with wᵢⱼ = −Ωᵢⱼ (the paper's Section II-A), from the
/// edges (as in the file, the order of `stress.weights`) and the weights: O(|E| log |E|),
/// no dense Ω.
pub(super) fn neighbours_of(
    stress: &StressDesign,
    edges: &[(usize, usize)],
    roles: &[Role],
) -> Vec<Vec<Neighbour>> {
    let n = roles.len();
    let mut lists: Vec<Vec<Neighbour>> = vec![Vec::new(); n];
    for (&(i, j), &weight) in edges.iter().zip(&stress.weights) {
        lists[i].push(Neighbour {
            index: j,
            weight,
            role: roles[j],
        });
        lists[j].push(Neighbour {
            index: i,
            weight,
            role: roles[i],
        });
    }
    for list in &mut lists {
        list.sort_by_key(|nb| nb.index);
    }
    lists
}
