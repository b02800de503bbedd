//! The formation's stress from the scenario file: an explicit matrix (`formation.stress`),
//! explicit edge weights (`formation.stress_weights`) or a design (`formation.stress_method`),
//! and the neighbour lists built from it.
//!
//! Why this exists: `resolve.rs` is long already, and these three fields interact (at most
//! one way of giving the stress; `stress_method` only applies when the stress is designed,
//! so giving it together with an explicit stress is an error rather than silently ignored).

use nalgebra::DMatrix;

use super::raw::RawFormation;
use super::{ConfigError, Neighbour, Role};
use crate::design::stress::{self, StressDesign, StressMethod};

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
        let omega = super::resolve::matrix("formation.stress", rows, Some(n), Some(n))?;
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
        None | Some("auto") => StressMethod::Auto,
        Some("sdp") => StressMethod::Sdp,
        Some("local") => StressMethod::Local,
        Some(other) => {
            return Err(ConfigError::invalid(
                "formation.stress_method",
                format!(
                    "{other:?} is not a stress method (expected \"sdp\", \"local\" or \"auto\")"
                ),
            ))
        }
    };
    stress::design_stress_with(method, positions, edges, leaders)
        .map_err(|e| stress_error("formation.edges", e))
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
