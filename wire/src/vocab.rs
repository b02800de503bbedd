//! The vocabulary every part of the project shares: roles, schemes, the trigger and
//! adaptive parameters of a slice, an agent's adaptive parameters, session ids, and
//! the neutral forms in which a named variant (a triggering rule, a plant) and its
//! figures travel.
//!
//! Why this exists: these types are used by the messages, the control core, the
//! scenario loader and the reports alike; living in none of them, they keep every
//! import pointing one way. Plain data: no numerics, no behaviour beyond checks.

use serde::{Deserialize, Serialize};

/// Which protocol of the paper runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// Full state measured: protocol (2)–(3), triggers (6.1)–(6.2), laws (7.1)–(7.3).
    State,
    /// Only q = Cp measured: observer protocol (40), triggers (42.1)–(42.2), laws (43.1)–(43.3).
    Output,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    Leader,
    Follower,
}

/// μ and ϖ of the threshold term μ·e^(−ϖt).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TriggerParams {
    pub mu: f64,
    pub varpi: f64,
}

/// Initial values of the adaptive parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveInit {
    pub gamma0: f64,
    pub varphi0: f64,
    pub phi0: f64,
    pub d0: f64,
}

/// The adaptive parameters of one agent: γ for leaders; φ, ϕ, d for followers.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Adaptive {
    pub gamma: Option<f64>,
    pub varphi: Option<f64>,
    pub phi: Option<f64>,
    pub d: Option<f64>,
}

/// A Zenoh session id (`ZenohId::to_le_bytes`): who sent a message.
pub type SourceId = [u8; 16];

/// A variant chosen by name with its numeric parameters, as neutral data (a slice's
/// triggering rule and plant). The control core's registries build the variant from
/// it and reject an unknown name or a bad value, naming it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Spec {
    pub name: String,
    /// (parameter, value) in the variant's own order.
    pub params: Vec<(String, f64)>,
}

impl Spec {
    /// The variant `name` without parameters.
    pub fn named(name: &str) -> Spec {
        Spec {
            name: name.to_owned(),
            params: Vec::new(),
        }
    }

    /// The value of parameter `name`, if given.
    pub fn param(&self, name: &str) -> Option<f64> {
        self.params.iter().find(|p| p.0 == name).map(|p| p.1)
    }
}

/// Named figures a variant reports of itself (a plant's heading, speed, guard counts),
/// in its own order; `None` for a figure that has no value (JSON `null`).
pub type Extras = Vec<(String, Option<f64>)>;

/// A host name: a key chunk of its own (non-empty, not beginning with `@`, none of
/// `/ * $ ? # ,` or spaces), so that `affine/@hosts/<name>/…` is one chunk.
pub fn check_host_name(name: &str) -> Result<(), String> {
    if name.is_empty()
        || name.starts_with('@')
        || name
            .chars()
            .any(|c| matches!(c, '/' | '*' | '$' | '?' | '#' | ',') || c.is_whitespace())
    {
        return Err(format!(
            "host name {name:?} must be non-empty, not begin with '@' and contain no '/', \
             '*', '$', '?', '#', ',' or spaces"
        ));
    }
    Ok(())
}
