//! What the control core makes of an [`AgentSlice`]: its matrices as nalgebra
//! matrices, its neighbours as the law takes them, its rule and plant built by the
//! registries, and samples between the wire's plain vectors and the law's.
//!
//! Why this exists: the slice is plain data in the message crate (no numerics); the
//! conversions and the checks that need the registries live here, once, for the
//! agent process and the in-process reference alike.

use nalgebra::{DMatrix, DVector};
use wire::{AgentSlice, Mat, SampleMsg};

use crate::law::{Neighbour, Sample};

/// Why a slice cannot be run: its rule or plant is unknown or badly parameterized.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BuildError {
    #[error("slice.rule: {0}")]
    Rule(crate::trigger::RuleError),
    #[error("slice.plant: {0}")]
    Plant(String),
}

/// A slice's matrix as a dense nalgebra matrix.
pub fn matrix(m: &Mat) -> DMatrix<f64> {
    DMatrix::from_row_slice(m.rows as usize, m.cols as usize, &m.data)
}

/// A dense matrix as the slice's plain data (row-major).
pub fn mat(m: &DMatrix<f64>) -> Mat {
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

/// The slice's neighbours as the law takes them (0-based indices, ascending).
pub fn neighbours(slice: &AgentSlice) -> Vec<Neighbour> {
    slice
        .neighbours
        .iter()
        .map(|nb| Neighbour {
            index: nb.id as usize - 1,
            weight: nb.weight,
            role: nb.role,
        })
        .collect()
}

/// A sample off the wire as the law holds it.
pub fn sample(msg: &SampleMsg) -> Sample {
    Sample {
        state: DVector::from_column_slice(&msg.state),
        comp: DVector::from_column_slice(&msg.comp),
    }
}

/// Whether the slice's rule and plant are known and well parameterized (the checks
/// beyond [`AgentSlice::check`]'s shapes and numbers).
pub fn check(slice: &AgentSlice) -> Result<(), BuildError> {
    crate::trigger::TriggerRule::from_spec(&slice.rule).map_err(BuildError::Rule)?;
    crate::plant::PlantModel::from_spec(&slice.plant, &matrix(&slice.a), &matrix(&slice.b))
        .map_err(BuildError::Plant)?;
    Ok(())
}
