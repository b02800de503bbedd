//! `adaptive`: the paper's rule (5) with (6.1)/(6.2) (state-based) or (42.1)/(42.2)
//! (output-based), the adaptive laws (7.x)/(43.x) running: the default, and
//! bit-identical to the project before rules were selectable.

/// tₖ is an event when fᵢ(tₖ) > 0 (eq. (5)).
pub(super) fn fires(f: f64) -> bool {
    f > 0.0
}
