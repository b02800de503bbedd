//! Named numeric parameters of a registry variant (a triggering rule, a plant): what
//! each variant declares it reads, and the values a scenario table or a slice's spec
//! gives.
//!
//! Why this exists: the registries of `trigger` and `plant` build variants by name
//! from neutral data; this leaf is what both share, so that the scenario loader can
//! check every key of `[trigger]` and `[plant]` against the registries without
//! knowing any variant.

use wire::Spec;

/// One parameter a variant reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Param {
    pub name: &'static str,
    /// Its value when not given; `None`: it must be given.
    pub default: Option<f64>,
    pub help: &'static str,
}

/// Named parameter values (a scenario table's, or a spec's).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Params(pub Vec<(String, f64)>);

impl Params {
    /// The value of `param` as given, or its default.
    pub fn get(&self, param: &Param) -> Option<f64> {
        self.0
            .iter()
            .find(|(n, _)| n == param.name)
            .map(|(_, v)| *v)
            .or(param.default)
    }

    /// Whether `name` was given.
    pub fn has(&self, name: &str) -> bool {
        self.0.iter().any(|(n, _)| n == name)
    }
}

impl From<&Spec> for Params {
    fn from(spec: &Spec) -> Params {
        Params(spec.params.clone())
    }
}
