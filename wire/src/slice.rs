//! One agent's part of a scenario: everything that agent needs, and nothing else.
//!
//! Why this exists: an agent process must not parse, design or validate the whole
//! scenario (at 1,000 agents that is seconds of CPU and hundreds of MB per process).
//! The coordinator validates and designs once, then hands each agent its
//! [`AgentSlice`]: the plant and gains, its row of Ω as neighbour weights, its
//! trigger and adaptive parameters and its initial state. Its size grows with the
//! agent's degree, not with n. Targets are not part of it: a leader receives p*ᵢ and
//! its compensation vᵢ (Remark 3) per epoch, computed by the coordinator.
//!
//! The slice travels over the wire, so [`AgentSlice::check`] rejects every
//! inconsistent or non-finite value, and the control core's registries reject an
//! unknown rule or plant (`control::build`), before a node is built from it. Plain
//! data: the scenario loader (`design`) makes slices, the control core runs them.

use serde::{Deserialize, Serialize};

use crate::link::{NetSlice, NetSliceError};
use crate::vocab::{AdaptiveInit, Role, Scheme, Spec, TriggerParams};

/// A dense matrix as plain data: `rows × cols`, row-major.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mat {
    pub rows: u32,
    pub cols: u32,
    pub data: Vec<f64>,
}

impl Mat {
    pub fn check(&self, field: &'static str, rows: usize, cols: usize) -> Result<(), SliceError> {
        if self.rows as usize != rows || self.cols as usize != cols {
            return Err(SliceError::Shape {
                field,
                found: (self.rows as usize, self.cols as usize),
                expected: (rows, cols),
            });
        }
        if self.data.len() != rows * cols {
            return Err(SliceError::Length {
                field,
                found: self.data.len(),
                expected: rows * cols,
            });
        }
        finite(field, &self.data)
    }
}

/// One neighbour j of the agent: its 1-based id, role and wᵢⱼ = −Ωᵢⱼ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SliceNeighbour {
    pub id: u32,
    pub role: Role,
    pub weight: f64,
}

/// Everything one agent runs on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentSlice {
    /// 1-based id, as in the paper.
    pub id: u32,
    /// Number of agents of the swarm (ids are 1..=n).
    pub n: u32,
    pub role: Role,
    pub scheme: Scheme,
    /// Euler step, s.
    pub dt: f64,
    /// A (d×d), B (d×m), K = −BᵀP (m×d).
    pub a: Mat,
    pub b: Mat,
    pub k_gain: Mat,
    /// C (r×d) and F = −QCᵀ (d×r): output-based scheme only.
    pub c: Option<Mat>,
    pub f_gain: Option<Mat>,
    /// Neighbours in ascending id.
    pub neighbours: Vec<SliceNeighbour>,
    /// The triggering rule this agent runs, by name with its own parameters (the
    /// control core's rule registry builds it).
    pub rule: Spec,
    /// μ, ϖ of this agent's role.
    pub mu: f64,
    pub varpi: f64,
    pub gamma0: f64,
    pub varphi0: f64,
    pub phi0: f64,
    pub d0: f64,
    /// p(0) and z(0), length d.
    pub p0: Vec<f64>,
    pub z0: Vec<f64>,
    /// The channel model of the links into this agent.
    pub net: NetSlice,
    /// The true plant pᵢ follows, by name with its parameters (the control core's
    /// plant registry builds it: linear, or the unicycle (56) with its guard).
    pub plant: Spec,
}

/// Why a slice is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SliceError {
    #[error("slice.{field} is {}×{}, expected {}×{}", .found.0, .found.1, .expected.0, .expected.1)]
    Shape {
        field: &'static str,
        found: (usize, usize),
        expected: (usize, usize),
    },
    #[error("slice.{field} has {found} entries, expected {expected}")]
    Length {
        field: &'static str,
        found: usize,
        expected: usize,
    },
    #[error("slice.{0} is not finite")]
    NonFinite(&'static str),
    #[error("slice.net: {0}")]
    Net(#[from] NetSliceError),
    #[error("slice.{field}: {message}")]
    Invalid {
        field: &'static str,
        message: String,
    },
}

fn finite(field: &'static str, xs: &[f64]) -> Result<(), SliceError> {
    if xs.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(SliceError::NonFinite(field))
    }
}

fn invalid(field: &'static str, message: impl Into<String>) -> SliceError {
    SliceError::Invalid {
        field,
        message: message.into(),
    }
}

impl AgentSlice {
    /// State dimension d.
    pub fn dim(&self) -> usize {
        self.a.rows as usize
    }

    /// Input dimension m.
    pub fn inputs(&self) -> usize {
        self.b.cols as usize
    }

    /// 0-based index.
    pub fn index(&self) -> usize {
        self.id as usize - 1
    }

    /// Every shape, every number and the neighbour list, as a received slice must be.
    pub fn check(&self) -> Result<(), SliceError> {
        if self.id == 0 || self.id > self.n {
            return Err(invalid(
                "id",
                format!(
                    "agent {} does not exist (agents are 1..={})",
                    self.id, self.n
                ),
            ));
        }
        let d = self.dim();
        let m = self.inputs();
        if d == 0 || m == 0 {
            return Err(invalid("a", "empty plant"));
        }
        self.a.check("a", d, d)?;
        self.b.check("b", d, m)?;
        self.k_gain.check("k_gain", m, d)?;
        match (&self.scheme, &self.c, &self.f_gain) {
            (Scheme::State, None, None) => {}
            (Scheme::Output, Some(c), Some(f)) => {
                let r = c.rows as usize;
                if r == 0 {
                    return Err(invalid("c", "empty output matrix"));
                }
                c.check("c", r, d)?;
                f.check("f_gain", d, r)?;
            }
            _ => {
                return Err(invalid(
                    "c",
                    "C and F are given exactly in the output-based scheme",
                ))
            }
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(invalid("dt", format!("must be > 0, found {}", self.dt)));
        }
        for (field, x) in [
            ("mu", self.mu),
            ("varpi", self.varpi),
            ("gamma0", self.gamma0),
            ("varphi0", self.varphi0),
            ("phi0", self.phi0),
        ] {
            if !(x.is_finite() && x > 0.0) {
                return Err(invalid(field, format!("must be > 0, found {x}")));
            }
        }
        if self.rule.name.is_empty() || self.rule.params.iter().any(|p| !p.1.is_finite()) {
            return Err(invalid("rule", "a rule needs a name and finite parameters"));
        }
        if self.plant.name.is_empty() || self.plant.params.iter().any(|p| !p.1.is_finite()) {
            return Err(invalid(
                "plant",
                "a plant needs a name and finite parameters",
            ));
        }
        if !(self.d0.is_finite() && self.d0 > 1.0) {
            return Err(invalid("d0", format!("must be > 1, found {}", self.d0)));
        }
        if self.p0.len() != d {
            return Err(SliceError::Length {
                field: "p0",
                found: self.p0.len(),
                expected: d,
            });
        }
        if self.z0.len() != d {
            return Err(SliceError::Length {
                field: "z0",
                found: self.z0.len(),
                expected: d,
            });
        }
        finite("p0", &self.p0)?;
        finite("z0", &self.z0)?;
        let mut last = 0u32;
        for nb in &self.neighbours {
            if nb.id == 0 || nb.id > self.n || nb.id == self.id || nb.id <= last {
                return Err(invalid(
                    "neighbours",
                    format!(
                        "neighbour {} is not a distinct other agent in ascending order (1..={})",
                        nb.id, self.n
                    ),
                ));
            }
            if !nb.weight.is_finite() {
                return Err(SliceError::NonFinite("neighbours.weight"));
            }
            last = nb.id;
        }
        self.net.check(self.neighbours.len())?;
        Ok(())
    }

    pub fn trigger(&self) -> TriggerParams {
        TriggerParams {
            mu: self.mu,
            varpi: self.varpi,
        }
    }

    pub fn adaptive(&self) -> AdaptiveInit {
        AdaptiveInit {
            gamma0: self.gamma0,
            varphi0: self.varphi0,
            phi0: self.phi0,
            d0: self.d0,
        }
    }
}
