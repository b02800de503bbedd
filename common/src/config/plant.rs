//! The `[plant]` part of validation: which true plant the agents' states follow.
//!
//! Why this exists: the unicycle (56) runs only with the linear model it is
//! feedback-linearized to (Case 2's double integrators), and its guard needs a
//! positive minimum speed; both are checked here, once, naming the field.

use super::raw::RawPlant;
use super::{ConfigError, System};
use crate::plant::{PlantModel, UnicycleParams};

/// `[plant]` into a [`PlantModel`]; no section is the linear plant.
pub(super) fn resolve_plant(
    raw: Option<&RawPlant>,
    system: &System,
) -> Result<PlantModel, ConfigError> {
    let Some(raw) = raw else {
        return Ok(PlantModel::Linear);
    };
    let model = match raw.model.as_str() {
        "linear" => {
            if raw.min_speed.is_some() {
                return Err(ConfigError::invalid(
                    "plant.min_speed",
                    "only the unicycle model has a minimum speed",
                ));
            }
            PlantModel::Linear
        }
        "unicycle" => {
            let Some(min_speed) = raw.min_speed else {
                return Err(ConfigError::invalid(
                    "plant.min_speed",
                    "missing: the unicycle needs the speed v_min > 0 below which its \
                     singularity guard acts",
                ));
            };
            let params = UnicycleParams { min_speed };
            params
                .check()
                .map_err(|m| ConfigError::invalid("plant.min_speed", m))?;
            PlantModel::Unicycle(params)
        }
        other => {
            return Err(ConfigError::invalid(
                "plant.model",
                format!("unknown plant {other:?} (known: \"linear\", \"unicycle\")"),
            ))
        }
    };
    model
        .check(&system.a, &system.b)
        .map_err(|m| ConfigError::invalid("plant.model", m))?;
    Ok(model)
}
