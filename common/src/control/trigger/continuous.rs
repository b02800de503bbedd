//! `continuous`: a broadcast at every instant (k = 1, 2, …; k = 0 is the initial
//! broadcast), so every neighbour always holds the current sample: the upper bound
//! on messages and the best error a sampled implementation of the protocol reaches.

pub(super) fn fires(k: u64) -> bool {
    k > 0
}
