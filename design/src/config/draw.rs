//! The seeded uniform draw of the initial states p(0).
//!
//! Why this exists: the loader draws them once and `Swarm::reseed` draws them again
//! for another seed (`compare --seeds`); both must give the same numbers for the
//! same seed, so the draw lives in one leaf.

use nalgebra::DMatrix;
use rand::distributions::{Distribution, Uniform};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// p(0) drawn uniformly in `range` per component with `seed`, row-major: agent 1's
/// components first, then agent 2's, ...
pub(super) fn draw_states(n: usize, d: usize, seed: u64, range: (f64, f64)) -> DMatrix<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let dist = Uniform::new(range.0, range.1);
    let mut m = DMatrix::zeros(n, d);
    for i in 0..n {
        for j in 0..d {
            m[(i, j)] = dist.sample(&mut rng);
        }
    }
    m
}
