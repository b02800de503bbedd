//! The true plant of an agent: what its state pᵢ does under its input uᵢ, behind one
//! registry.
//!
//! Why this exists: the paper designs for the linear system ṗ = Ap + Bu (1), and its
//! Case 2 vehicles are unicycles (56) that it replaces by double integrators through
//! dynamic feedback linearization. The control law, the observer (40), the triggers
//! and the samples on the wire only ever see pᵢ, ẑᵢ and uᵢ; which plant turns uᵢ
//! into the next pᵢ is this module's business alone, one file per variant
//! implementing [`PlantKind`] (`kind.rs`), listed once in [`plants!`] below:
//!
//! - [`linear`]: ṗ = Ap + Bu (1), one forward-Euler step — the project's default;
//! - [`unicycle`]: the unicycle (56) with its speed as an extra state, driven through
//!   the inverse of its decoupling matrix so that p = (x, v̄ cos θ, y, v̄ sin θ) is a
//!   double integrator away from v̄ = 0, with an explicit guard at v̄ = 0;
//! - [`external`]: a plant outside the process (over Zenoh, the agent's business):
//!   its step only keeps uᵢ, and pᵢ (or qᵢ = Cpᵢ) comes from its measurements.
//!
//! [`PlantModel`] is the validated choice (scenario file; a slice carries it as a
//! [`Spec`]); [`Plant`] is the running plant inside one agent. **Adding a plant is one
//! file and one line in the list** (see ARCHITECTURE.md, "Add a plant").

mod kind;

use nalgebra::{DMatrix, DVector};
use wire::{Extras, Spec};

pub use kind::PlantKind;

use crate::params::{Param, Params};

/// What the registry knows of one plant, for help texts and error messages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantInfo {
    pub name: &'static str,
    pub help: &'static str,
    pub params: &'static [Param],
    pub trace_columns: &'static [&'static str],
}

/// The registry: `Variant => module::Type` per plant, each module one file.
macro_rules! plants {
    ($($variant:ident => $module:ident :: $ty:ident),+ $(,)?) => {
        $(pub mod $module;)+

        /// The registered plants' files (for the test that finds unregistered ones).
        #[cfg(test)]
        const MODULES: &[&str] = &[$(stringify!($module)),+];

        /// A validated plant model: one variant per plant of the registry.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum PlantModel {
            $($variant($module::$ty),)+
        }

        /// The running plant of one agent.
        #[derive(Debug, Clone)]
        pub enum Plant {
            $($variant(<$module::$ty as PlantKind>::State),)+
        }

        /// Every plant, in registry order.
        pub const PLANTS: &[PlantInfo] = &[
            $(PlantInfo {
                name: <$module::$ty as PlantKind>::NAME,
                help: <$module::$ty as PlantKind>::HELP,
                params: <$module::$ty as PlantKind>::PARAMS,
                trace_columns: <$module::$ty as PlantKind>::TRACE_COLUMNS,
            },)+
        ];

        impl PlantModel {
            /// The plant's name (one of [`PLANTS`]).
            pub fn name(&self) -> &'static str {
                match self {
                    $(PlantModel::$variant(_) => <$module::$ty as PlantKind>::NAME,)+
                }
            }

            /// The plant called `name` with `params`, checked against (A, B).
            /// Errors: (the field under `plant.`, the message).
            pub fn build(
                name: &str,
                params: &Params,
                a: &DMatrix<f64>,
                b: &DMatrix<f64>,
            ) -> Result<PlantModel, (&'static str, String)> {
                $(if name == <$module::$ty as PlantKind>::NAME {
                    let model = <$module::$ty as PlantKind>::from_params(params)?;
                    <$module::$ty as PlantKind>::check(&model, a, b).map_err(|m| ("model", m))?;
                    return Ok(PlantModel::$variant(model));
                })+
                Err(("model", format!("unknown plant {name:?} (known: {})", names().join(", "))))
            }

            /// Its parameter values.
            pub fn params(&self) -> Vec<(String, f64)> {
                match self {
                    $(PlantModel::$variant(m) => m.params(),)+
                }
            }

            /// The trace columns it adds after the state.
            pub fn trace_columns(&self) -> &'static [&'static str] {
                match self {
                    $(PlantModel::$variant(_) => <$module::$ty as PlantKind>::TRACE_COLUMNS,)+
                }
            }
        }

        impl Plant {
            /// The plant of `model` at the initial state `p0`, and the initial pᵢ it
            /// gives.
            pub fn new(
                model: &PlantModel,
                a: &DMatrix<f64>,
                b: &DMatrix<f64>,
                p0: DVector<f64>,
            ) -> (Plant, DVector<f64>) {
                match model {
                    $(PlantModel::$variant(m) => {
                        let (state, p) = m.start(a, b, p0);
                        (Plant::$variant(state), p)
                    })+
                }
            }

            /// One step of length `dt` under the input `u`, held over the step; `p`
            /// is pᵢ(tₖ) on entry and pᵢ(tₖ₊₁) on return.
            pub fn step(&mut self, dt: f64, u: &DVector<f64>, p: &mut DVector<f64>) {
                match self {
                    $(Plant::$variant(s) => <$module::$ty as PlantKind>::step(s, dt, u, p),)+
                }
            }

            /// Puts the plant at state `p` (a restarted agent resuming).
            pub fn reset_to(&mut self, p: &mut DVector<f64>) {
                match self {
                    $(Plant::$variant(s) => <$module::$ty as PlantKind>::reset_to(s, p),)+
                }
            }

            /// The values of the plant's trace columns now.
            pub fn trace_values(&self) -> Vec<f64> {
                match self {
                    $(Plant::$variant(s) => <$module::$ty as PlantKind>::trace_values(s),)+
                }
            }

            /// Its figures after `steps` instants of `dt`, for the report.
            pub fn report(&self, steps: u64, dt: f64) -> Extras {
                match self {
                    $(Plant::$variant(s) => <$module::$ty as PlantKind>::report(s, steps, dt),)+
                }
            }
        }
    };
}

plants! {
    Linear => linear::Linear,
    Unicycle => unicycle::UnicycleParams,
    External => external::External,
}

impl Plant {
    /// The external plant's state (`None` for a plant simulated in the process).
    pub fn external(&self) -> Option<&external::ExternalState> {
        match self {
            Plant::External(s) => Some(s),
            _ => None,
        }
    }

    pub fn external_mut(&mut self) -> Option<&mut external::ExternalState> {
        match self {
            Plant::External(s) => Some(s),
            _ => None,
        }
    }

    /// The measured output qᵢ the observer uses instead of Cpᵢ (an external plant in
    /// the output-based scheme); `None` otherwise.
    pub fn measured_output(&self) -> Option<&DVector<f64>> {
        self.external().and_then(|s| s.output.as_ref())
    }
}

impl Default for PlantModel {
    /// The paper's linear plant (1).
    fn default() -> PlantModel {
        PlantModel::Linear(linear::Linear)
    }
}

/// Every plant's name, in registry order.
pub fn names() -> Vec<&'static str> {
    PLANTS.iter().map(|p| p.name).collect()
}

/// Every parameter some plant reads, once each.
pub fn all_params() -> Vec<Param> {
    let mut out: Vec<Param> = Vec::new();
    for p in PLANTS.iter().flat_map(|p| p.params) {
        if !out.iter().any(|q| q.name == p.name) {
            out.push(*p);
        }
    }
    out
}

impl PlantModel {
    /// The plant a slice names, checked against (A, B); the message names the field.
    pub fn from_spec(
        spec: &Spec,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
    ) -> Result<PlantModel, String> {
        PlantModel::build(&spec.name, &Params::from(spec), a, b)
            .map_err(|(field, message)| format!("{field}: {message}"))
    }

    /// The plant as a slice carries it.
    pub fn spec(&self) -> Spec {
        Spec {
            name: self.name().to_owned(),
            params: self.params(),
        }
    }

    /// Whether the plant lives outside the agent's process.
    pub fn is_external(&self) -> bool {
        matches!(self, PlantModel::External(_))
    }

    /// Whether this is the paper's linear plant.
    pub fn is_linear(&self) -> bool {
        matches!(self, PlantModel::Linear(_))
    }
}

/// The trace columns of the plant called `name` (none for an unknown name).
pub fn columns_of(name: &str) -> &'static [&'static str] {
    PLANTS
        .iter()
        .find(|p| p.name == name)
        .map_or(&[], |p| p.trace_columns)
}

#[cfg(test)]
mod registry_tests {
    /// Every plant file of `plant/` is in the `plants!` registry, each under a name
    /// of its own.
    #[test]
    fn every_plant_file_is_registered() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/plant");
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let Some(stem) = path.file_stem().and_then(|s| s.to_str()) else {
                continue;
            };
            if path.extension().is_some_and(|e| e == "rs") && !["mod", "kind"].contains(&stem) {
                assert!(
                    super::MODULES.contains(&stem),
                    "control/src/plant/{stem}.rs is not in the plants! registry of \
                     plant/mod.rs: add one line `Variant => {stem}::Type,`"
                );
            }
        }
        let names: Vec<_> = super::PLANTS.iter().map(|p| p.name).collect();
        for (i, n) in names.iter().enumerate() {
            assert!(!names[..i].contains(n), "two plants are called {n:?}");
        }
    }
}
