//! The numeric parameters of `[trigger]` and `[plant]`, read by name against the
//! registries of the control core, so that the loader names every bad key.
//!
//! Why this exists: a rule's or a plant's parameters are declared in its own file
//! (`control::trigger`, `control::plant`); this leaf turns a table's extra keys into
//! [`Params`], refusing a key no variant reads and a value that is not a number.

use std::collections::BTreeMap;

use control::params::{Param, Params};

use super::ConfigError;

/// The keys of `table` (beyond the section's own) as parameters, each one of `known`
/// (by name) and a number; `section` names the table in errors (`trigger`, `plant`).
pub(super) fn read(
    section: &str,
    own: &[&str],
    table: &BTreeMap<String, toml::Value>,
    known: &[Param],
) -> Result<Params, ConfigError> {
    let mut out = Vec::with_capacity(table.len());
    for (key, value) in table {
        if !known.iter().any(|p| p.name == key) {
            let mut names: Vec<&str> = own.to_vec();
            names.extend(known.iter().map(|p| p.name));
            return Err(ConfigError::Parse {
                message: format!(
                    "unknown field `{key}` in [{section}], expected one of {}",
                    names
                        .iter()
                        .map(|n| format!("`{n}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            });
        }
        let x = match value {
            toml::Value::Integer(i) => *i as f64,
            toml::Value::Float(f) => *f,
            other => {
                return Err(ConfigError::invalid(
                    format!("{section}.{key}"),
                    format!("must be a number, found {other}"),
                ))
            }
        };
        out.push((key.clone(), x));
    }
    Ok(Params(out))
}
