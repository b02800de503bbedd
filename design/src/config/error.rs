//! The one error type of configuration loading: every variant says where.

/// A configuration error. `Invalid` names the field (`formation.edges[3]`) and says
/// what is wrong with its value; agent ids in messages are 1-based as in the paper.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The I/O error is part of the message, not a `source`: a chain printed with
    /// `{:#}` would otherwise say it twice.
    #[error("cannot read {path}: {cause}")]
    Io { path: String, cause: std::io::Error },
    /// TOML syntax, a wrong type or an unknown field (the message names it and the line).
    #[error("{message}")]
    Parse { message: String },
    #[error("{field}: {message}")]
    Invalid { field: String, message: String },
}

impl ConfigError {
    pub(crate) fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        ConfigError::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The field an `Invalid` error names, if any.
    pub fn field(&self) -> Option<&str> {
        match self {
            ConfigError::Invalid { field, .. } => Some(field),
            _ => None,
        }
    }
}
