//! `static`: the paper's functions (6.x)/(42.x) with every adaptive parameter frozen
//! at its initial value: γᵢ = γᵢ(0) for leaders, φᵢ = φᵢ(0), ϕᵢ = ϕᵢ(0) and the
//! coupling dᵢ = dᵢ(0) of (3) for followers. It is the static event-triggered
//! design the adaptive one is meant to improve on; the laws (7.x)/(43.x) and ḋᵢ are
//! simply not integrated (see `Trigger::adapts`).

/// tₖ is an event when fᵢ(tₖ) > 0, as in (5).
pub(super) fn fires(f: f64) -> bool {
    f > 0.0
}
