//! The `[plant]` part of validation: which true plant the agents' states follow, by
//! name from the control core's plant registry, with its own parameters.
//!
//! Why this exists: a plant may run only with the linear model it fits (the unicycle
//! with Case 2's double integrators) and may need parameters (the unicycle's guard
//! speed); both are checked here, once, naming the field.

use control::params::Params;
use control::plant::{self, PlantModel, PLANTS};

use super::raw::RawPlant;
use super::{ConfigError, System};

/// `[plant]` into a [`PlantModel`]; no section is the linear plant.
pub(super) fn resolve_plant(
    raw: Option<&RawPlant>,
    system: &System,
) -> Result<PlantModel, ConfigError> {
    let Some(raw) = raw else {
        return Ok(PlantModel::default());
    };
    let params = super::params::read("plant", &["model"], &raw.params, &plant::all_params())?;
    if let Some(info) = PLANTS.iter().find(|p| p.name == raw.model) {
        if let Some((key, _)) = params
            .0
            .iter()
            .find(|(k, _)| !info.params.iter().any(|p| p.name == k))
        {
            let owners: Vec<&str> = PLANTS
                .iter()
                .filter(|p| p.params.iter().any(|q| q.name == key))
                .map(|p| p.name)
                .collect();
            return Err(ConfigError::invalid(
                format!("plant.{key}"),
                format!(
                    "only the {} plant has this parameter, not {:?}",
                    owners.join(", "),
                    raw.model
                ),
            ));
        }
    }
    build(&raw.model, &params, system)
}

fn build(name: &str, params: &Params, system: &System) -> Result<PlantModel, ConfigError> {
    PlantModel::build(name, params, &system.a, &system.b)
        .map_err(|(field, message)| ConfigError::invalid(format!("plant.{field}"), message))
}
