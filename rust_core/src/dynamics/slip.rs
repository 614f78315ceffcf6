//! The sim-to-real gap of the paper's hardware experiment (Sec. V-C, "oil on one wheel"): a
//! differential-drive wheel model under the unicycle inputs with a slip factor on one wheel, an
//! unmodelled, systematic disturbance outside the noise bound V.
//!
//! # Model
//!
//! A differential-drive robot with wheel radius `r` and track (wheel separation) `b` turns wheel
//! speeds `(ω_L, ω_R)` into the unicycle inputs
//!
//! ```text
//! v = r (ω_R + ω_L) / 2,        ω = r (ω_R − ω_L) / b,
//! ```
//!
//! so a commanded `(u1, u2) = (v, ω)` asks for `r ω_R = v + ω b/2` and `r ω_L = v − ω b/2`
//! ([`wheel_speeds`], [`body_velocity`]). Oil on one wheel lets it deliver only `(1 − s)` of its
//! commanded speed, `s ∈ [0, 1]` (0: no slip, 1: the wheel spins freely). With slip on the right
//! wheel the delivered inputs are
//!
//! ```text
//! v' = v − s (v + ω b/2) / 2,   ω' = ω − s (v + ω b/2) / b,
//! ```
//!
//! and with slip on the left wheel `v' = v − s (v − ω b/2)/2`, `ω' = ω + s (v − ω b/2)/b`
//! (substitute `(1 − s) ω_wheel` into the two equations above). The wheel radius cancels: it
//! fixes the wheel speeds, not the delivered motion. [`SlipModel::effective_input`] evaluates this
//! closed form, which for `s = 0` subtracts exact zeros and so returns the (projected) command
//! bit for bit: zero slip is the nominal dynamics exactly, not only up to rounding.
//!
//! One step projects the command with `Proj_U` (the controller's saturation), maps it through the
//! slipping wheel, and steps the delivered input with the nominal exact discretisation
//! ([`super::unicycle::step`]) plus the bounded noise. The delivered input is not projected again:
//! slip only shrinks one wheel's speed, and the delivered `(v', ω')` is what the floor imposes.
//!
//! Defaults are the TurtleBot3 Waffle Pi of the paper's hardware experiment (ROBOTIS e-Manual,
//! TurtleBot3 specifications): wheel radius 0.033 m, track 0.287 m.

use super::batch::{check_len, step_rows, RobotBatch, Simulator};
use super::projection::project_input;
use super::unicycle::step;
use super::{DynamicsError, Input, RobotParams, State};

/// TurtleBot3 Waffle Pi wheel radius (m).
pub const TURTLEBOT3_WHEEL_RADIUS: f64 = 0.033;

/// TurtleBot3 Waffle Pi track, the distance between the wheels (m).
pub const TURTLEBOT3_TRACK: f64 = 0.287;

/// The differential-drive geometry: wheel radius `r` and track `b`, both positive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelGeometry {
    /// Wheel radius r (m).
    pub wheel_radius: f64,
    /// Track b: distance between the two wheels (m).
    pub track: f64,
}

impl Default for WheelGeometry {
    /// The TurtleBot3 Waffle Pi ([`TURTLEBOT3_WHEEL_RADIUS`], [`TURTLEBOT3_TRACK`]).
    fn default() -> Self {
        Self {
            wheel_radius: TURTLEBOT3_WHEEL_RADIUS,
            track: TURTLEBOT3_TRACK,
        }
    }
}

impl WheelGeometry {
    /// Checks both lengths are finite and positive; names the first one that is not.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        for (field, value) in [("wheel_radius", self.wheel_radius), ("track", self.track)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(DynamicsError::InvalidParam {
                    field,
                    requirement: "finite and > 0",
                    value,
                });
            }
        }
        Ok(())
    }
}

/// Which wheel slips.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Wheel {
    /// The left wheel.
    Left,
    /// The right wheel (the default).
    #[default]
    Right,
}

/// Wheel speeds `[ω_L, ω_R]` (rad per unit time) that realise the unicycle input `(v, ω)`.
pub fn wheel_speeds(geometry: &WheelGeometry, input: Input) -> [f64; 2] {
    let [v, w] = input;
    let half_turn = 0.5 * w * geometry.track;
    [
        (v - half_turn) / geometry.wheel_radius,
        (v + half_turn) / geometry.wheel_radius,
    ]
}

/// The unicycle input `(v, ω)` of wheel speeds `[ω_L, ω_R]`:
/// `v = r (ω_R + ω_L)/2`, `ω = r (ω_R − ω_L)/b`.
pub fn body_velocity(geometry: &WheelGeometry, wheels: [f64; 2]) -> Input {
    let [wl, wr] = wheels;
    let r = geometry.wheel_radius;
    [0.5 * r * (wr + wl), r * (wr - wl) / geometry.track]
}

/// A robot whose `wheel` delivers `(1 − slip)` of its commanded speed. See the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipModel {
    geometry: WheelGeometry,
    wheel: Wheel,
    slip: f64,
}

impl SlipModel {
    /// Slip `slip ∈ [0, 1]` on `wheel` of a robot with `geometry`.
    pub fn new(geometry: WheelGeometry, wheel: Wheel, slip: f64) -> Result<Self, DynamicsError> {
        geometry.validate()?;
        check_slip(slip)?;
        Ok(Self {
            geometry,
            wheel,
            slip,
        })
    }

    /// The wheel geometry.
    pub fn geometry(&self) -> WheelGeometry {
        self.geometry
    }

    /// The slipping wheel.
    pub fn wheel(&self) -> Wheel {
        self.wheel
    }

    /// The slip factor s.
    pub fn slip(&self) -> f64 {
        self.slip
    }

    /// The same robot with slip factor `slip` (validated).
    pub fn with_slip(&self, slip: f64) -> Result<Self, DynamicsError> {
        Self::new(self.geometry, self.wheel, slip)
    }

    /// The input `(v', ω')` the robot delivers when commanded `input` (used as given, not
    /// projected), by the closed form of the module docs; exactly `input` when `s = 0`.
    #[inline]
    pub fn effective_input(&self, input: Input) -> Input {
        let [v, w] = input;
        let b = self.geometry.track;
        let s = self.slip;
        match self.wheel {
            // r ω_R = v + ω b/2 loses the fraction s.
            Wheel::Right => {
                let lost = s * (v + 0.5 * w * b);
                [v - 0.5 * lost, w - lost / b]
            }
            // r ω_L = v − ω b/2 loses the fraction s.
            Wheel::Left => {
                let lost = s * (v - 0.5 * w * b);
                [v - 0.5 * lost, w + lost / b]
            }
        }
    }

    /// One step: `Proj_U` on the command, the slipping wheel, then the nominal exact
    /// discretisation with additive `noise`.
    #[inline]
    pub fn step(&self, state: State, input: Input, noise: State, params: &RobotParams) -> State {
        let delivered = self.effective_input(project_input(input, params));
        step(state, delivered, noise, params.tau)
    }
}

fn check_slip(slip: f64) -> Result<(), DynamicsError> {
    if slip.is_finite() && (0.0..=1.0).contains(&slip) {
        Ok(())
    } else {
        Err(DynamicsError::InvalidParam {
            field: "slip",
            requirement: "finite and in [0, 1]",
            value: slip,
        })
    }
}

/// Steps every state in place under `models[i]` (one model per robot, so a batch can mix slip
/// factors) with its input and optional noise row; rayon from [`super::PAR_THRESHOLD`] robots.
pub fn step_batch_slip(
    states: &mut [State],
    inputs: &[Input],
    noise: Option<&[State]>,
    models: &[SlipModel],
    params: &RobotParams,
) -> Result<(), DynamicsError> {
    check_len("slip models", states.len(), models.len())?;
    step_rows(states, inputs, noise, |i, x, u, nu| {
        models[i].step(x, u, nu, params)
    })
}

/// N slipping robots: a nominal [`Simulator`] (states, and noise streams drawn exactly as it draws
/// them, robot `i` on stream `i` of the seed) whose robots step through their own slip models;
/// with every slip factor 0 it reproduces the nominal simulator's trajectories bit for bit.
#[derive(Debug, Clone)]
pub struct SlipSimulator {
    robots: Simulator,
    models: Vec<SlipModel>,
}

impl SlipSimulator {
    /// One robot per entry of `slips` (each in `[0, 1]`), all with `geometry` and slip on
    /// `wheel`, at the origin with heading 0, noise streams from `seed`.
    pub fn new(
        params: RobotParams,
        geometry: WheelGeometry,
        wheel: Wheel,
        slips: &[f64],
        seed: u64,
    ) -> Result<Self, DynamicsError> {
        let robots = Simulator::new(params, slips.len(), seed)?;
        let models = slips
            .iter()
            .map(|&s| SlipModel::new(geometry, wheel, s))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { robots, models })
    }

    /// The per-robot slip models.
    pub fn models(&self) -> &[SlipModel] {
        &self.models
    }

    /// Replaces every slip factor; one per robot, each in `[0, 1]`.
    pub fn set_slips(&mut self, slips: &[f64]) -> Result<(), DynamicsError> {
        check_len("slips", self.models.len(), slips.len())?;
        let models = self
            .models
            .iter()
            .zip(slips)
            .map(|(m, &s)| m.with_slip(s))
            .collect::<Result<Vec<_>, _>>()?;
        self.models = models;
        Ok(())
    }
}

impl RobotBatch for SlipSimulator {
    fn params(&self) -> &RobotParams {
        self.robots.params()
    }

    fn states(&self) -> &[State] {
        self.robots.states()
    }

    fn set_states(&mut self, states: &[State]) -> Result<(), DynamicsError> {
        self.robots.set_states(states)
    }

    fn reseed(&mut self, seed: u64) {
        self.robots.reseed(seed);
    }

    /// Steps every robot under its slip model.
    fn step(&mut self, inputs: &[Input], with_noise: bool) -> Result<&[State], DynamicsError> {
        let params = *self.robots.params();
        let models = &self.models;
        self.robots.step_with(inputs, with_noise, |i, x, u, nu| {
            models[i].step(x, u, nu, &params)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{step_projected, PAR_THRESHOLD};

    fn model(wheel: Wheel, slip: f64) -> SlipModel {
        SlipModel::new(WheelGeometry::default(), wheel, slip).unwrap()
    }

    fn commands() -> Vec<Input> {
        (0..40)
            .map(|i| {
                let t = i as f64;
                [0.3 * (0.37 * t).sin(), 0.2 * (0.11 * t + 0.5).cos()]
            })
            .collect()
    }

    #[test]
    fn wheel_speeds_and_body_velocity_are_inverse() {
        let g = WheelGeometry::default();
        for u in commands() {
            let back = body_velocity(&g, wheel_speeds(&g, u));
            assert!((back[0] - u[0]).abs() < 1e-15 && (back[1] - u[1]).abs() < 1e-15);
        }
        // Closed form: turning on the spot at ω = 1 needs ω_R = −ω_L = b/(2r).
        let w = wheel_speeds(&g, [0.0, 1.0]);
        let expect = TURTLEBOT3_TRACK / (2.0 * TURTLEBOT3_WHEEL_RADIUS);
        assert!((w[1] - expect).abs() < 1e-12 && (w[0] + expect).abs() < 1e-12);
    }

    #[test]
    fn effective_input_is_the_wheel_model() {
        // Oracle: convert to wheel speeds, scale the slipping wheel, convert back.
        let g = WheelGeometry {
            wheel_radius: 0.05,
            track: 0.4,
        };
        for wheel in [Wheel::Left, Wheel::Right] {
            for s in [0.0, 0.1, 0.35, 0.8, 1.0] {
                let m = SlipModel::new(g, wheel, s).unwrap();
                for u in commands() {
                    let mut w = wheel_speeds(&g, u);
                    let k = if wheel == Wheel::Left { 0 } else { 1 };
                    w[k] *= 1.0 - s;
                    let want = body_velocity(&g, w);
                    let got = m.effective_input(u);
                    assert!(
                        (got[0] - want[0]).abs() < 1e-14 && (got[1] - want[1]).abs() < 1e-14,
                        "{wheel:?} s={s} u={u:?}: {got:?} vs {want:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn full_slip_on_the_right_wheel_pivots_about_the_left_wheel() {
        // s = 1: the right wheel stands still and the left one alone drives the robot about it:
        // v' = r ω_L / 2, ω' = −r ω_L / b, with r ω_L = v = 0.2 for a straight command.
        let g = WheelGeometry::default();
        let m = model(Wheel::Right, 1.0);
        let u = [0.2, 0.0];
        let e = m.effective_input(u);
        assert!((e[0] - 0.1).abs() < 1e-15);
        assert!((e[1] + 0.2 / g.track).abs() < 1e-15);
        // A straight command with slip on the right wheel turns the robot right (ω' < 0), on the
        // left wheel left.
        assert!(model(Wheel::Right, 0.3).effective_input(u)[1] < 0.0);
        assert!(model(Wheel::Left, 0.3).effective_input(u)[1] > 0.0);
    }

    #[test]
    fn zero_slip_is_the_nominal_step_bit_for_bit() {
        let p = RobotParams::default();
        for wheel in [Wheel::Left, Wheel::Right] {
            let m = model(wheel, 0.0);
            let mut x: State = [3.0, 3.0, 3.925];
            let mut y = x;
            for (k, u) in commands().into_iter().enumerate() {
                let nu = [1e-3 * (k as f64).sin(), -1e-3, 5e-4];
                // Commands beyond the bounds too: the projection is the same.
                let u = [u[0] * 1.5, u[1] * 1.5];
                x = m.step(x, u, nu, &p);
                y = step_projected(y, u, nu, &p);
                assert_eq!(x, y, "{wheel:?} step {k}");
            }
        }
    }

    #[test]
    fn slip_steps_the_delivered_input_with_the_nominal_discretisation() {
        let p = RobotParams::default();
        let m = model(Wheel::Right, 0.4);
        let x = [1.0, 2.0, 0.3];
        let u = [0.5, -0.4];
        let nu = [1e-3, 0.0, -1e-3];
        let delivered = m.effective_input(project_input(u, &p));
        assert_eq!(m.step(x, u, nu, &p), step(x, delivered, nu, p.tau));
        // Straight command: the slipping robot covers (1 − s/2) of the nominal distance.
        let d = m.step([0.0; 3], [0.2, 0.0], [0.0; 3], &p);
        let z = step([0.0; 3], [0.2, 0.0], [0.0; 3], 1.0);
        let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let sinc = crate::dynamics::sinc(0.5 * delivered_turn(&m, 0.2));
        assert!((len - 0.2 * 0.8 * sinc).abs() < 1e-15, "{len}");
        assert!(z[0] > len);
    }

    fn delivered_turn(m: &SlipModel, v: f64) -> f64 {
        m.effective_input([v, 0.0])[1]
    }

    #[test]
    fn batch_equals_single_steps_serial_and_parallel() {
        let p = RobotParams::default();
        for n in [1, 9, PAR_THRESHOLD + 1] {
            let models: Vec<SlipModel> = (0..n)
                .map(|i| model(Wheel::Left, (i % 5) as f64 / 5.0))
                .collect();
            let start: Vec<State> = (0..n).map(|i| [i as f64 * 1e-3, 1.0, 0.2]).collect();
            let u: Vec<Input> = (0..n)
                .map(|i| [0.2, 0.1 * ((i % 3) as f64 - 1.0)])
                .collect();
            let nu: Vec<State> = (0..n)
                .map(|i| [1e-3, -1e-3, (i % 2) as f64 * 1e-4])
                .collect();
            let mut xs = start.clone();
            step_batch_slip(&mut xs, &u, Some(&nu), &models, &p).unwrap();
            let mut ys = start.clone();
            step_batch_slip(&mut ys, &u, None, &models, &p).unwrap();
            for i in 0..n {
                assert_eq!(xs[i], models[i].step(start[i], u[i], nu[i], &p));
                assert_eq!(ys[i], models[i].step(start[i], u[i], [0.0; 3], &p));
            }
        }
    }

    #[test]
    fn zero_slip_simulator_reproduces_the_nominal_simulator() {
        let p = RobotParams::default();
        for n in [4, PAR_THRESHOLD] {
            let start: Vec<State> = (0..n)
                .map(|i| [3.0, 3.0 + i as f64 * 1e-4, 3.925])
                .collect();
            let u: Vec<Input> = (0..n)
                .map(|i| [0.22, 0.15 * ((i % 7) as f64 / 7.0)])
                .collect();
            let mut nominal = Simulator::new(p, n, 21).unwrap();
            let mut slip =
                SlipSimulator::new(p, WheelGeometry::default(), Wheel::Right, &vec![0.0; n], 21)
                    .unwrap();
            nominal.set_states(&start).unwrap();
            slip.set_states(&start).unwrap();
            for _ in 0..6 {
                nominal.step(&u, true).unwrap();
                slip.step(&u, true).unwrap();
            }
            assert_eq!(nominal.states(), slip.states());
            // With slip the same noise gives a different, still reproducible, trajectory.
            let run = |seed| {
                let mut s = SlipSimulator::new(
                    p,
                    WheelGeometry::default(),
                    Wheel::Right,
                    &vec![0.3; n],
                    seed,
                )
                .unwrap();
                s.set_states(&start).unwrap();
                for _ in 0..6 {
                    s.step(&u, true).unwrap();
                }
                s.states().to_vec()
            };
            let a = run(21);
            assert_eq!(a, run(21));
            assert_ne!(a.as_slice(), nominal.states());
        }
    }

    #[test]
    fn invalid_arguments_are_named() {
        let g = WheelGeometry::default();
        for (bad, field) in [(-0.1, "slip"), (1.5, "slip"), (f64::NAN, "slip")] {
            match SlipModel::new(g, Wheel::Right, bad) {
                Err(DynamicsError::InvalidParam { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{other:?}"),
            }
        }
        let g0 = WheelGeometry {
            wheel_radius: 0.0,
            track: 0.2,
        };
        assert!(matches!(
            SlipModel::new(g0, Wheel::Left, 0.1),
            Err(DynamicsError::InvalidParam {
                field: "wheel_radius",
                ..
            })
        ));
        let p = RobotParams::default();
        let mut s = SlipSimulator::new(p, g, Wheel::Left, &[0.1, 0.2], 0).unwrap();
        assert!(matches!(
            s.set_slips(&[0.1]),
            Err(DynamicsError::LengthMismatch { what: "slips", .. })
        ));
        assert!(matches!(
            s.set_slips(&[0.1, 2.0]),
            Err(DynamicsError::InvalidParam { field: "slip", .. })
        ));
        assert!(s.step(&[[0.0; 2]], false).is_err());
        let mut xs = vec![[0.0; 3]; 2];
        assert!(matches!(
            step_batch_slip(&mut xs, &[[0.0; 2]; 2], None, &[s.models()[0]], &p),
            Err(DynamicsError::LengthMismatch {
                what: "slip models",
                ..
            })
        ));
    }
}
