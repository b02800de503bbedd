//! The scenario's `[recovery]` section: what `coordinator run` does when an agent
//! process dies mid-run (the `--restart` and `--max-restarts` flags override it).
//!
//! ```toml
//! [recovery]
//! restart = "on-failure"   # or "never" (the default): the run fails, naming the agent
//! max_restarts = 3         # per agent
//! ```

use serde::Deserialize;

use super::ConfigError;

/// The section as written.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRecovery {
    pub restart: Option<String>,
    pub max_restarts: Option<i64>,
}

/// The validated section.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Recovery {
    /// Restart a dead agent for the same id, resuming from its last sample.
    pub restart_on_failure: bool,
    /// Restarts allowed per agent (when restarting at all).
    pub max_restarts: u32,
}

impl Default for Recovery {
    fn default() -> Self {
        Recovery {
            restart_on_failure: false,
            max_restarts: 3,
        }
    }
}

impl Recovery {
    pub fn resolve(raw: Option<&RawRecovery>) -> Result<Recovery, ConfigError> {
        let mut r = Recovery::default();
        let Some(raw) = raw else {
            return Ok(r);
        };
        match raw.restart.as_deref() {
            None | Some("never") => {}
            Some("on-failure") => r.restart_on_failure = true,
            Some(other) => {
                return Err(ConfigError::invalid(
                    "recovery.restart",
                    format!("\"{other}\" is not \"never\" or \"on-failure\""),
                ))
            }
        }
        if let Some(m) = raw.max_restarts {
            r.max_restarts = u32::try_from(m)
                .ok()
                .filter(|&m| m <= 1000)
                .ok_or_else(|| {
                    ConfigError::invalid(
                        "recovery.max_restarts",
                        format!("must be in 0..=1000, found {m}"),
                    )
                })?;
        }
        Ok(r)
    }
}
