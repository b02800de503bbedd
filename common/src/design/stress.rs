//! The stress matrix Ω of a graph and nominal configuration (Zhao 2018).
use nalgebra::DMatrix;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StressError {
    #[error("placeholder")]
    Placeholder,
}

#[derive(Debug, Clone)]
pub struct StressDesign {
    pub omega: DMatrix<f64>,
}
