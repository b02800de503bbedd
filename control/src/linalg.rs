//! Tiny dense kernels with a fixed summation order, shared by the law and the plants.
//!
//! The core spells its matrix–vector products out so that the order of every
//! floating-point addition is fixed by this file alone: the simulator and the agent
//! process then agree to the bit.

use nalgebra::{DMatrix, DVector};

/// out += m · x, summing over columns in ascending order for each row.
pub fn matvec_add(out: &mut DVector<f64>, m: &DMatrix<f64>, x: &DVector<f64>) {
    for r in 0..m.nrows() {
        let mut s = 0.0;
        for c in 0..m.ncols() {
            s += m[(r, c)] * x[c];
        }
        out[r] += s;
    }
}

/// m · x.
pub fn matvec(m: &DMatrix<f64>, x: &DVector<f64>) -> DVector<f64> {
    let mut out = DVector::zeros(m.nrows());
    matvec_add(&mut out, m, x);
    out
}

/// x ← x + dt · dx.
pub fn euler(x: &mut DVector<f64>, dt: f64, dx: &DVector<f64>) {
    for i in 0..x.len() {
        x[i] += dt * dx[i];
    }
}

/// ‖x‖².
pub fn norm2(x: &DVector<f64>) -> f64 {
    let mut s = 0.0;
    for v in x.iter() {
        s += v * v;
    }
    s
}

/// The observer derivative of the output-based scheme, ż = Az + Bu + F(Cz − Cp)
/// (40), with q = Cp measured from the true state, or `measured` when the plant
/// measured it itself (an external plant); None in the state-based scheme.
/// (The plant's own step is `crate::plant`'s.)
pub fn observer_derivative(
    spec: &crate::law::AgentSpec,
    p: &DVector<f64>,
    z: &DVector<f64>,
    u: &DVector<f64>,
    measured: Option<&DVector<f64>>,
) -> Option<DVector<f64>> {
    let (Some(c), Some(f)) = (&spec.c, &spec.f_gain) else {
        return None;
    };
    let mut bu = matvec(&spec.b, u);
    // Cz − q with q = Cp.
    let mut innov = matvec(c, z);
    let computed;
    let q = match measured {
        Some(q) => q,
        None => {
            computed = matvec(c, p);
            &computed
        }
    };
    for i in 0..innov.len() {
        innov[i] -= q[i];
    }
    matvec_add(&mut bu, &spec.a, z);
    matvec_add(&mut bu, f, &innov);
    Some(bu)
}
