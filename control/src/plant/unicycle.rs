//! The unicycle of the paper's Case 2 (56), feedback-linearized to a double
//! integrator, with an explicit guard at its singularity.
//!
//! Why this exists: the paper replaces its unicycles by double integrators and never
//! simulates the vehicles themselves; this plant does, so a run shows what the
//! linearization costs on wheeled robots.
//!
//! The vehicle (56) with its forward speed made a state (dynamic extension, the
//! "dynamic feedback linearization" the paper cites):
//!
//! ```text
//!   ẋ = v̄ cos θ,   ẏ = v̄ sin θ,   θ̇ = ω,   v̄̇ = a              (56) + v̄̇ = a
//! ```
//!
//! Its linearizing state is p = (x, v̄ cos θ, y, v̄ sin θ), the ordering of Case 2's
//! A and B (`configs/case2-output.toml`), and
//!
//! ```text
//!   d/dt (v̄ cos θ, v̄ sin θ) = M(θ, v̄) (a, ω),   M = [[cos θ, −v̄ sin θ], [sin θ, v̄ cos θ]],
//! ```
//!
//! so (a, ω) = M⁻¹u makes p a double integrator p̈ = u with the controller's input u:
//! a = cos θ·u₁ + sin θ·u₂ (the part of u along the heading), ω = (−sin θ·u₁ +
//! cos θ·u₂)/v̄ (the part across it, divided by the speed).
//!
//! **The singularity.** det M = v̄: at v̄ = 0 the vehicle cannot accelerate sideways,
//! and that is exactly where a formation comes to rest. The guard is a *minimum
//! speed* v_min in the inverse: while |v̄| < v_min, ω = (−sin θ·u₁ + cos θ·u₂)/(±v_min)
//! (the sign of v̄, + at v̄ = 0). Below v_min the vehicle therefore turns on the spot
//! towards the commanded acceleration (towards its opposite when reversing) at a
//! bounded rate |ω| ≤ ‖u‖/v_min, while the part of u along the heading is applied
//! exactly; the lateral acceleration it achieves is v̄ω = (|v̄|/v_min)·(its lateral
//! command), attenuated, never amplified. Why this and not the alternatives:
//! an off-axis point (controlling x + ℓ cos θ instead of x) is nonsingular but moves
//! the controlled point off the vehicle's centre, so p would no longer be the paper's
//! state; a regularized inverse ω ∝ v̄/(v̄² + v_min²) vanishes at v̄ = 0 and leaves a
//! vehicle at rest, heading across its command, stuck at a spurious equilibrium,
//! which the minimum speed does not (at rest, ω ≠ 0 unless u is along the heading).
//! Every step with |v̄| < v_min is counted (`guard_steps`), and so are
//! the episodes (entries into the guard) and the step the last one began, so a
//! report tells the passages through v̄ = 0 on the way from the final rest.
//!
//! Each instant is one forward-Euler step of (x, y, θ, v̄) with (a, ω) held, as every
//! plant of the project; it matches the linear plant's Euler step of p to O(dt²) per
//! step (the positions exactly, since ẋ = v̄ cos θ is p's second component).
//! Initial heading and speed come from p(0): v̄₀ = ‖(p₁, p₃)‖ ≥ 0, θ₀ = atan2(p₃, p₁)
//! (θ₀ = 0 when v̄₀ = 0).

use nalgebra::{DMatrix, DVector};
use wire::Extras;

use super::PlantKind;
use crate::params::{Param, Params};

/// `min_speed`: the speed v_min below which the guard acts; it must be given.
const MIN_SPEED: Param = Param {
    name: "min_speed",
    default: None,
    help: "unicycle: the speed v_min > 0 below which the singularity guard acts",
};

/// The vehicle behind the plant, as its report and trace show it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vehicle {
    /// Heading θ, rad, in [−π, π).
    pub heading: f64,
    /// Signed forward speed v̄.
    pub speed: f64,
    /// Euler steps in which the singularity guard was active (|v̄| below the
    /// minimum speed in the inverse of the decoupling matrix).
    pub guard_steps: u64,
    /// Times the guard switched on (passages through low speed, and the final rest).
    pub guard_entries: u64,
    /// The step the guard episode in force began, if the guard is active now.
    pub guard_since: Option<u64>,
    /// Largest turn rate |ω| commanded so far, rad/s (at most ‖u‖/v_min).
    pub max_turn_rate: f64,
}

/// Parameters of the unicycle plant (`[plant] model = "unicycle"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnicycleParams {
    /// v_min > 0: the speed below which the singularity guard replaces |v̄| in the
    /// inverse of the decoupling matrix.
    pub min_speed: f64,
}

impl UnicycleParams {
    /// `min_speed` finite and > 0.
    pub fn check(&self) -> Result<(), String> {
        if self.min_speed.is_finite() && self.min_speed > 0.0 {
            Ok(())
        } else {
            Err(format!("min_speed must be > 0, found {}", self.min_speed))
        }
    }
}

/// A of Case 2's double integrators, state (x, vx, y, vy).
const A: [[f64; 4]; 4] = [
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
    [0.0, 0.0, 0.0, 0.0],
];
/// B of Case 2's double integrators: u = (ẍ, ÿ).
const B: [[f64; 2]; 4] = [[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]];

/// Whether (A, B) is the double integrator the unicycle is linearized to.
pub fn check_linearized(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<(), String> {
    let same = a.shape() == (4, 4)
        && b.shape() == (4, 2)
        && (0..4).all(|r| (0..4).all(|c| a[(r, c)] == A[r][c]))
        && (0..4).all(|r| (0..2).all(|c| b[(r, c)] == B[r][c]));
    if same {
        Ok(())
    } else {
        Err(format!(
            "the unicycle is linearized to Case 2's double integrators, state \
             [x, v̄ cos θ, y, v̄ sin θ]: system.A must be {A:?} and system.B {B:?}"
        ))
    }
}

/// The inputs of one step: (a, ω) and whether the guard set ω.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inputs {
    /// Forward acceleration a = v̄̇.
    pub a: f64,
    /// Turn rate ω = θ̇.
    pub omega: f64,
    /// |v̄| < v_min: ω used ±v_min in place of v̄.
    pub guarded: bool,
}

/// One unicycle: its position, heading and speed, and its guard count.
#[derive(Debug, Clone, PartialEq)]
pub struct Unicycle {
    pub x: f64,
    pub y: f64,
    /// θ, rad, kept in [−π, π).
    pub theta: f64,
    /// v̄, signed (negative when reversing).
    pub speed: f64,
    pub params: UnicycleParams,
    pub guard_steps: u64,
    /// Times the guard switched on.
    pub guard_entries: u64,
    /// The step the current guard episode began (None outside the guard).
    pub guard_since: Option<u64>,
    /// Steps taken.
    pub steps: u64,
    /// Largest |ω| commanded so far, rad/s.
    pub max_turn_rate: f64,
}

/// θ in [−π, π).
fn wrap(theta: f64) -> f64 {
    use std::f64::consts::PI;
    (theta + PI).rem_euclid(2.0 * PI) - PI
}

impl Unicycle {
    /// The vehicle at p = (x, vx, y, vy): v̄ = ‖(vx, vy)‖, θ = atan2(vy, vx), θ = 0
    /// at rest. `p` has 4 components (checked with the slice).
    pub fn from_p(p: &[f64], params: UnicycleParams) -> Unicycle {
        let (vx, vy) = (p[1], p[3]);
        let speed = vx.hypot(vy);
        let theta = if speed > 0.0 { vy.atan2(vx) } else { 0.0 };
        Unicycle {
            x: p[0],
            y: p[2],
            theta,
            speed,
            params,
            guard_steps: 0,
            guard_entries: 0,
            guard_since: None,
            steps: 0,
            max_turn_rate: 0.0,
        }
    }

    /// p = (x, v̄ cos θ, y, v̄ sin θ).
    pub fn p(&self) -> [f64; 4] {
        let (s, c) = self.theta.sin_cos();
        [self.x, self.speed * c, self.y, self.speed * s]
    }

    /// (a, ω) = M(θ, v̄)⁻¹ u, with the minimum-speed guard below v_min.
    pub fn inputs(&self, u: [f64; 2]) -> Inputs {
        let (s, c) = self.theta.sin_cos();
        let along = c * u[0] + s * u[1];
        let across = -s * u[0] + c * u[1];
        let vmin = self.params.min_speed;
        let guarded = self.speed.abs() < vmin;
        let divisor = if !guarded {
            self.speed
        } else if self.speed < 0.0 {
            -vmin
        } else {
            vmin
        };
        Inputs {
            a: along,
            omega: across / divisor,
            guarded,
        }
    }

    /// (ẋ, ẏ, θ̇, v̄̇) of (56) with the dynamic extension, under `inputs`.
    pub fn derivatives(&self, inputs: &Inputs) -> [f64; 4] {
        let (s, c) = self.theta.sin_cos();
        [self.speed * c, self.speed * s, inputs.omega, inputs.a]
    }

    /// One forward-Euler step of length `dt` with u held: (a, ω) = M⁻¹u at tₖ.
    pub fn step(&mut self, dt: f64, u: [f64; 2]) {
        let inputs = self.inputs(u);
        let d = self.derivatives(&inputs);
        self.x += dt * d[0];
        self.y += dt * d[1];
        self.theta = wrap(self.theta + dt * d[2]);
        self.speed += dt * d[3];
        if !inputs.guarded {
            self.guard_since = None;
        } else if self.guard_since.is_none() {
            self.guard_since = Some(self.steps);
            self.guard_entries += 1;
        }
        self.guard_steps += u64::from(inputs.guarded);
        self.steps += 1;
        self.max_turn_rate = self.max_turn_rate.max(inputs.omega.abs());
    }

    pub fn vehicle(&self) -> Vehicle {
        Vehicle {
            heading: self.theta,
            speed: self.speed,
            guard_steps: self.guard_steps,
            guard_entries: self.guard_entries,
            guard_since: self.guard_since,
            max_turn_rate: self.max_turn_rate,
        }
    }
}

impl PlantKind for UnicycleParams {
    const NAME: &'static str = "unicycle";
    const HELP: &'static str = "the unicycle (56) feedback-linearized to Case 2's double \
        integrators, with a minimum-speed guard at its singularity";
    const PARAMS: &'static [Param] = &[MIN_SPEED];
    const TRACE_COLUMNS: &'static [&'static str] = &["theta", "speed"];
    type State = Unicycle;

    fn from_params(p: &Params) -> Result<Self, (&'static str, String)> {
        let Some(min_speed) = p.get(&MIN_SPEED) else {
            return Err((
                MIN_SPEED.name,
                "missing: the unicycle needs the speed v_min > 0 below which its \
                 singularity guard acts"
                    .to_owned(),
            ));
        };
        let params = UnicycleParams { min_speed };
        params.check().map_err(|m| (MIN_SPEED.name, m))?;
        Ok(params)
    }

    fn params(&self) -> Vec<(String, f64)> {
        vec![(MIN_SPEED.name.to_owned(), self.min_speed)]
    }

    fn check(&self, a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<(), String> {
        self.check()?;
        check_linearized(a, b)
    }

    fn start(
        &self,
        _a: &DMatrix<f64>,
        _b: &DMatrix<f64>,
        p0: DVector<f64>,
    ) -> (Unicycle, DVector<f64>) {
        let u = Unicycle::from_p(p0.as_slice(), *self);
        let p = DVector::from_column_slice(&u.p());
        (u, p)
    }

    fn step(v: &mut Unicycle, dt: f64, u: &DVector<f64>, p: &mut DVector<f64>) {
        v.step(dt, [u[0], u[1]]);
        p.copy_from_slice(&v.p());
    }

    fn reset_to(v: &mut Unicycle, p: &mut DVector<f64>) {
        let mut fresh = Unicycle::from_p(p.as_slice(), v.params);
        fresh.steps = v.steps;
        *v = fresh;
        p.copy_from_slice(&v.p());
    }

    fn trace_values(v: &Unicycle) -> Vec<f64> {
        vec![v.theta, v.speed]
    }

    /// report.json's `vehicle`: final heading and speed, the guard's steps, share,
    /// entries and the time the final rest began (null if moving), the largest turn
    /// rate.
    fn report(v: &Unicycle, steps: u64, dt: f64) -> Extras {
        let x = v.vehicle();
        vec![
            ("final_heading_rad".into(), Some(x.heading)),
            ("final_speed".into(), Some(x.speed)),
            ("guard_steps".into(), Some(x.guard_steps as f64)),
            (
                "guard_fraction".into(),
                Some(x.guard_steps as f64 / steps.max(1) as f64),
            ),
            ("guard_entries".into(), Some(x.guard_entries as f64)),
            ("at_rest_from_s".into(), x.guard_since.map(|k| k as f64 * dt)),
            ("max_turn_rate".into(), Some(x.max_turn_rate)),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PARAMS: UnicycleParams = UnicycleParams { min_speed: 0.1 };

    /// The exact double integrator under u(t): p = (x, vx, y, vy).
    fn double_integrator(p: [f64; 4], u: impl Fn(f64) -> [f64; 2], dt: f64, n: usize) -> [f64; 4] {
        let mut p = p;
        for k in 0..n {
            let uk = u(k as f64 * dt);
            // The step of the linear plant (exact for u held over the step in v,
            // Euler in x, as the project's linear plant).
            p = [
                p[0] + dt * p[1],
                p[1] + dt * uk[0],
                p[2] + dt * p[3],
                p[3] + dt * uk[1],
            ];
        }
        p
    }

    #[test]
    fn the_inverse_decouples_exactly_away_from_the_singularity() {
        // d/dt (v̄ cos θ, v̄ sin θ) = M (a, ω) must equal u for every heading and
        // every speed at or above v_min, forwards and reversing.
        for &speed in &[0.1, 0.5, 3.0, -0.2, -4.0] {
            for k in 0..16 {
                let theta = -3.0 + 0.4 * k as f64;
                let v = Unicycle {
                    x: 0.0,
                    y: 0.0,
                    theta,
                    speed,
                    params: PARAMS,
                    guard_steps: 0,
                    guard_entries: 0,
                    guard_since: None,
                    steps: 0,
                    max_turn_rate: 0.0,
                };
                let u = [1.7 - 0.3 * k as f64, -0.9 + 0.2 * k as f64];
                let i = v.inputs(u);
                assert!(!i.guarded);
                let (s, c) = theta.sin_cos();
                let ax = i.a * c - speed * i.omega * s;
                let ay = i.a * s + speed * i.omega * c;
                assert!((ax - u[0]).abs() < 1e-12 && (ay - u[1]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn the_linearized_unicycle_follows_the_double_integrator() {
        // A smooth open-loop input that keeps the speed well above v_min: the
        // unicycle's p tracks the double integrator's, and the gap is first order in
        // dt (Euler of a different coordinate system), so it shrinks with dt.
        let p0 = [1.0, 2.0, -1.0, 0.5];
        let u = |t: f64| [0.3 * (0.7 * t).cos(), 0.4 * (0.5 * t).sin()];
        let t_end = 5.0;
        let mut gaps = Vec::new();
        for &dt in &[0.01, 0.001] {
            let n = (t_end / dt) as usize;
            let mut v = Unicycle::from_p(&p0, PARAMS);
            for k in 0..n {
                v.step(dt, u(k as f64 * dt));
                assert!(v.speed.abs() > 1.0, "stays away from the singularity");
            }
            assert_eq!(v.guard_steps, 0);
            let q = double_integrator(p0, u, dt, n);
            let gap = v
                .p()
                .iter()
                .zip(q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            gaps.push(gap);
        }
        assert!(gaps[0] < 2e-3, "dt = 0.01: gap {}", gaps[0]);
        assert!(gaps[1] < 2e-4, "dt = 0.001: gap {}", gaps[1]);
        assert!(gaps[1] < 0.2 * gaps[0], "first order in dt: {gaps:?}");
    }

    #[test]
    fn one_step_matches_the_linear_plant_to_second_order() {
        let p0 = [0.5, -1.2, 2.0, 0.8];
        let u = [2.0, -1.5];
        let dt = 0.01;
        let mut v = Unicycle::from_p(&p0, PARAMS);
        v.step(dt, u);
        let q = double_integrator(p0, |_| u, dt, 1);
        let p = v.p();
        // Positions exactly (ẋ = v̄ cos θ = p₁), velocities to O(dt²).
        assert_eq!(p[0], q[0]);
        assert_eq!(p[2], q[2]);
        assert!((p[1] - q[1]).abs() < 10.0 * dt * dt);
        assert!((p[3] - q[3]).abs() < 10.0 * dt * dt);
    }

    #[test]
    fn initial_heading_and_speed_come_from_p0() {
        let v = Unicycle::from_p(&[1.0, -3.0, 2.0, 4.0], PARAMS);
        assert_eq!(v.speed, 5.0);
        assert_eq!(v.theta, 4.0f64.atan2(-3.0));
        let p = v.p();
        assert!((p[1] + 3.0).abs() < 1e-15 && (p[3] - 4.0).abs() < 1e-15);
        assert_eq!((p[0], p[2]), (1.0, 2.0));
        // At rest: θ = 0, p unchanged.
        let rest = Unicycle::from_p(&[1.0, 0.0, 2.0, 0.0], PARAMS);
        assert_eq!((rest.speed, rest.theta), (0.0, 0.0));
        assert_eq!(rest.p(), [1.0, 0.0, 2.0, 0.0]);
    }

    #[test]
    fn the_guard_turns_a_vehicle_at_rest_towards_its_command() {
        // At rest, heading along x, commanded straight along +y: the plain inverse
        // divides by v̄ = 0; the guard turns left at ‖u‖/v_min, finite, and counts.
        let mut v = Unicycle::from_p(&[0.0, 0.0, 0.0, 0.0], PARAMS);
        let i = v.inputs([0.0, 1.0]);
        assert!(i.guarded);
        assert_eq!(i.a, 0.0);
        assert_eq!(i.omega, 1.0 / PARAMS.min_speed);
        for _ in 0..200 {
            v.step(0.01, [0.0, 1.0]);
            assert!(v.p().iter().all(|x| x.is_finite()));
        }
        assert!(
            v.guard_steps > 0 && v.guard_steps < 200,
            "{}",
            v.guard_steps
        );
        // Having turned towards +y it accelerates along it and leaves the guard.
        assert!(
            (v.theta - std::f64::consts::FRAC_PI_2).abs() < 0.1,
            "{}",
            v.theta
        );
        assert!(v.speed > PARAMS.min_speed && v.y > 0.0);
        // Reversing slowly: the guard divides by −v_min, so the lateral acceleration
        // v̄ω has the commanded sign, attenuated by |v̄|/v_min.
        let slow = Unicycle {
            speed: -0.05,
            ..Unicycle::from_p(&[0.0; 4], PARAMS)
        };
        let i = slow.inputs([0.0, 1.0]);
        assert!(i.guarded);
        let lateral = slow.speed * i.omega;
        assert!((lateral - 0.5).abs() < 1e-12, "{lateral}");
    }

    #[test]
    fn only_case2_double_integrators_are_accepted() {
        let a = DMatrix::from_fn(4, 4, |r, c| A[r][c]);
        let b = DMatrix::from_fn(4, 2, |r, c| B[r][c]);
        assert!(check_linearized(&a, &b).is_ok());
        let mut a2 = a.clone();
        a2[(1, 0)] = -1.0;
        assert!(check_linearized(&a2, &b).is_err());
        assert!(check_linearized(&DMatrix::zeros(2, 2), &DMatrix::zeros(2, 1)).is_err());
        assert!(UnicycleParams { min_speed: 0.0 }.check().is_err());
        assert!(UnicycleParams {
            min_speed: f64::NAN
        }
        .check()
        .is_err());
    }
}
