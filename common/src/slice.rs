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
//! inconsistent or non-finite value before a [`crate::node::Node`] is built from it.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::channel::{NetSlice, NetSliceError};
use crate::config::{AdaptiveInit, Neighbour, Role, Scheme, Swarm, TriggerParams};
use crate::control::TriggerRule;
use crate::plant::PlantModel;

/// A dense matrix as plain data: `rows × cols`, row-major.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mat {
    pub rows: u32,
    pub cols: u32,
    pub data: Vec<f64>,
}

impl Mat {
    pub fn of(m: &DMatrix<f64>) -> Mat {
        let mut data = Vec::with_capacity(m.len());
        for r in 0..m.nrows() {
            for c in 0..m.ncols() {
                data.push(m[(r, c)]);
            }
        }
        Mat {
            rows: m.nrows() as u32,
            cols: m.ncols() as u32,
            data,
        }
    }

    pub fn to_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.rows as usize, self.cols as usize, &self.data)
    }

    fn check(&self, field: &'static str, rows: usize, cols: usize) -> Result<(), SliceError> {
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
    /// The triggering rule this agent runs, with its own parameters.
    pub rule: TriggerRule,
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
    /// The true plant pᵢ follows (linear, or the unicycle (56) with its guard).
    pub plant: PlantModel,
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
    /// Agent `index` (0-based) of a validated swarm.
    pub fn of(swarm: &Swarm, index: usize) -> AgentSlice {
        let sys = &swarm.system;
        let role = swarm.roles[index];
        let trigger: TriggerParams = match role {
            Role::Leader => swarm.trigger_leader,
            Role::Follower => swarm.trigger_follower,
        };
        let AdaptiveInit {
            gamma0,
            varphi0,
            phi0,
            d0,
        } = swarm.adaptive;
        let init = &swarm.initial[index];
        AgentSlice {
            id: (index + 1) as u32,
            n: swarm.n as u32,
            role,
            scheme: swarm.scheme,
            dt: swarm.dt,
            a: Mat::of(&sys.a),
            b: Mat::of(&sys.b),
            k_gain: Mat::of(&sys.k_gain),
            c: sys.c.as_ref().map(Mat::of),
            f_gain: sys.f_gain.as_ref().map(Mat::of),
            neighbours: swarm.neighbours[index]
                .iter()
                .map(|nb| SliceNeighbour {
                    id: (nb.index + 1) as u32,
                    role: nb.role,
                    weight: nb.weight,
                })
                .collect(),
            rule: swarm.trigger_rule,
            mu: trigger.mu,
            varpi: trigger.varpi,
            gamma0,
            varphi0,
            phi0,
            d0,
            p0: init.p.iter().copied().collect(),
            z0: init.z.iter().copied().collect(),
            net: swarm.network.slice(index, &swarm.neighbours[index]),
            plant: swarm.plant,
        }
    }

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
        self.rule
            .check()
            .map_err(|e| invalid("rule", e.to_string()))?;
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
        self.plant
            .check(&self.a.to_matrix(), &self.b.to_matrix())
            .map_err(|m| invalid("plant", m))?;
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

    /// Neighbours as the control core takes them (0-based indices).
    pub fn core_neighbours(&self) -> Vec<Neighbour> {
        self.neighbours
            .iter()
            .map(|nb| Neighbour {
                index: nb.id as usize - 1,
                weight: nb.weight,
                role: nb.role,
            })
            .collect()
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

    pub fn p0(&self) -> DVector<f64> {
        DVector::from_column_slice(&self.p0)
    }

    pub fn z0(&self) -> DVector<f64> {
        DVector::from_column_slice(&self.z0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case1() -> Swarm {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/case1-state.toml");
        Swarm::load(std::path::Path::new(path)).unwrap()
    }

    #[test]
    fn slices_of_a_valid_swarm_check() {
        let swarm = case1();
        for i in 0..swarm.n {
            let s = AgentSlice::of(&swarm, i);
            s.check().unwrap();
            assert_eq!(s.a.to_matrix(), swarm.system.a);
            assert_eq!(s.core_neighbours(), swarm.neighbours[i]);
        }
    }

    #[test]
    fn bad_slices_are_rejected() {
        let good = AgentSlice::of(&case1(), 4);
        let mut s = good.clone();
        s.k_gain.data.pop();
        assert!(matches!(s.check(), Err(SliceError::Length { .. })));
        let mut s = good.clone();
        s.p0[0] = f64::NAN;
        assert_eq!(s.check(), Err(SliceError::NonFinite("p0")));
        let mut s = good.clone();
        s.neighbours.reverse();
        assert!(matches!(
            s.check(),
            Err(SliceError::Invalid {
                field: "neighbours",
                ..
            })
        ));
        let mut s = good.clone();
        s.d0 = 1.0;
        assert!(s.check().is_err());
        let mut s = good.clone();
        s.rule = TriggerRule::Periodic { period: 0 };
        assert!(matches!(
            s.check(),
            Err(SliceError::Invalid { field: "rule", .. })
        ));
        let mut s = good.clone();
        s.id = 11;
        assert!(s.check().is_err());
        // Case 1's plant is not the double integrator a unicycle is linearized to.
        let mut s = good;
        s.plant = PlantModel::Unicycle(crate::plant::UnicycleParams { min_speed: 0.1 });
        assert!(matches!(
            s.check(),
            Err(SliceError::Invalid { field: "plant", .. })
        ));
    }
}
