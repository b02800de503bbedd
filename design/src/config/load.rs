//! Reading a scenario file: TOML text into the raw structs, then validation into a
//! [`Swarm`].

use std::path::Path;

use super::raw::RawConfig;
use super::resolve::resolve;
use super::swarm::Swarm;
use super::ConfigError;

impl Swarm {
    /// Reads, parses and validates a scenario file.
    pub fn load(path: &Path) -> Result<Swarm, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|cause| ConfigError::Io {
            path: path.display().to_string(),
            cause,
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "swarm".to_owned());
        Self::from_toml(&text, &stem)
    }

    /// Parses and validates TOML text; `default_name` is used when the file has no `name`.
    pub fn from_toml(text: &str, default_name: &str) -> Result<Swarm, ConfigError> {
        let raw: RawConfig = toml::from_str(text).map_err(|e| ConfigError::Parse {
            message: e.to_string(),
        })?;
        resolve(raw, default_name)
    }
}
