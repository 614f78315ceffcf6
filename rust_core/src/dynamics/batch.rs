//! Stepping many robots at once: [`step_batch`] over slices and the [`Simulator`] (N robots, each
//! with its own seeded noise stream). Serial below [`PAR_THRESHOLD`] robots (the N = 1 path does
//! no allocation), rayon above it. Results do not depend on the thread count.

use rayon::prelude::*;

use super::noise::NoiseSource;
use super::unicycle::step_projected;
use super::{DynamicsError, Input, RobotParams, State};

/// Batches of at least this many robots are stepped in parallel with rayon.
pub const PAR_THRESHOLD: usize = 4096;

/// The batch length check shared by the nominal and the slip batch steppers.
pub(super) fn check_len(
    what: &'static str,
    expected: usize,
    got: usize,
) -> Result<(), DynamicsError> {
    if expected == got {
        Ok(())
    } else {
        Err(DynamicsError::LengthMismatch {
            what,
            expected,
            got,
        })
    }
}

/// Steps every state in place with its (projected) input and optional noise row.
pub fn step_batch(
    states: &mut [State],
    inputs: &[Input],
    noise: Option<&[State]>,
    params: &RobotParams,
) -> Result<(), DynamicsError> {
    step_rows(states, inputs, noise, |_, x, u, nu| {
        step_projected(x, u, nu, params)
    })
}

/// The batch loop shared by the nominal and the slip steppers: state `i` becomes
/// `next(i, x, u, ν)` with its input and noise row (zeros without noise); serial below
/// [`PAR_THRESHOLD`] rows, rayon from it.
pub(super) fn step_rows(
    states: &mut [State],
    inputs: &[Input],
    noise: Option<&[State]>,
    next: impl Fn(usize, State, Input, State) -> State + Sync,
) -> Result<(), DynamicsError> {
    check_len("inputs", states.len(), inputs.len())?;
    if let Some(nu) = noise {
        check_len("noise", states.len(), nu.len())?;
    }
    let one = |(i, (x, u)): (usize, (&mut State, &Input))| {
        let nu = noise.map_or([0.0; 3], |nu| nu[i]);
        *x = next(i, *x, *u, nu);
    };
    if states.len() >= PAR_THRESHOLD {
        states
            .par_iter_mut()
            .zip(inputs.par_iter())
            .enumerate()
            .for_each(one);
    } else {
        states.iter_mut().zip(inputs).enumerate().for_each(one);
    }
    Ok(())
}

/// What the batch simulators ([`Simulator`], [`super::SlipSimulator`]) share: N robots with their
/// states and their own seeded noise streams, stepped together.
pub trait RobotBatch {
    /// The robot parameters.
    fn params(&self) -> &RobotParams;

    /// Number of robots.
    fn num_robots(&self) -> usize {
        self.states().len()
    }

    /// The current states.
    fn states(&self) -> &[State];

    /// Replaces every state; the slice must have one row per robot.
    fn set_states(&mut self, states: &[State]) -> Result<(), DynamicsError>;

    /// Restarts every noise stream from `seed`.
    fn reseed(&mut self, seed: u64);

    /// Steps every robot with its command, drawing noise when `with_noise`.
    fn step(&mut self, inputs: &[Input], with_noise: bool) -> Result<&[State], DynamicsError>;
}

/// N robots with their own noise streams: robot `i` draws from stream `i` of the seed, so a run is
/// reproducible from `(seed, initial states, inputs)` whatever the thread count.
#[derive(Debug, Clone)]
pub struct Simulator {
    params: RobotParams,
    states: Vec<State>,
    noise: Vec<NoiseSource>,
}

impl Simulator {
    /// `num_robots` robots at the origin with heading 0, noise streams from `seed`.
    pub fn new(params: RobotParams, num_robots: usize, seed: u64) -> Result<Self, DynamicsError> {
        params.validate()?;
        let noise = (0..num_robots)
            .map(|i| NoiseSource::new(seed, i as u64, params.noise_bound))
            .collect();
        Ok(Self {
            params,
            states: vec![[0.0; 3]; num_robots],
            noise,
        })
    }

    /// Steps robot `i` to `next(i, x, u, ν)`, `ν` drawn from its stream when `with_noise` (zeros
    /// otherwise); serial below [`PAR_THRESHOLD`] robots, rayon from it.
    pub(super) fn step_with(
        &mut self,
        inputs: &[Input],
        with_noise: bool,
        next: impl Fn(usize, State, Input, State) -> State + Sync,
    ) -> Result<&[State], DynamicsError> {
        check_len("inputs", self.states.len(), inputs.len())?;
        let one = |(i, ((x, u), n)): (usize, ((&mut State, &Input), &mut NoiseSource))| {
            let nu = if with_noise { n.sample() } else { [0.0; 3] };
            *x = next(i, *x, *u, nu);
        };
        if self.states.len() >= PAR_THRESHOLD {
            self.states
                .par_iter_mut()
                .zip(inputs.par_iter())
                .zip(self.noise.par_iter_mut())
                .enumerate()
                .for_each(one);
        } else {
            self.states
                .iter_mut()
                .zip(inputs)
                .zip(&mut self.noise)
                .enumerate()
                .for_each(one);
        }
        Ok(&self.states)
    }
}

impl RobotBatch for Simulator {
    fn params(&self) -> &RobotParams {
        &self.params
    }

    fn states(&self) -> &[State] {
        &self.states
    }

    fn set_states(&mut self, states: &[State]) -> Result<(), DynamicsError> {
        check_len("states", self.states.len(), states.len())?;
        self.states.copy_from_slice(states);
        Ok(())
    }

    fn reseed(&mut self, seed: u64) {
        for (i, n) in self.noise.iter_mut().enumerate() {
            n.reseed(seed, i as u64);
        }
    }

    /// Steps every robot with its (projected) input.
    fn step(&mut self, inputs: &[Input], with_noise: bool) -> Result<&[State], DynamicsError> {
        let params = self.params;
        self.step_with(inputs, with_noise, |_, x, u, nu| {
            step_projected(x, u, nu, &params)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::unicycle::step;

    fn inputs(n: usize) -> Vec<Input> {
        (0..n)
            .map(|i| {
                [
                    0.3 * ((i as f64) * 0.37).sin(),
                    0.2 * ((i as f64) * 0.11).cos(),
                ]
            })
            .collect()
    }

    #[test]
    fn batch_equals_single_steps_serial_and_parallel() {
        let p = RobotParams::default();
        for n in [1, 7, PAR_THRESHOLD + 3] {
            let start: Vec<State> = (0..n)
                .map(|i| [i as f64 * 1e-3, 1.0, i as f64 * 0.01])
                .collect();
            let u = inputs(n);
            let nu: Vec<State> = (0..n)
                .map(|i| [1e-3, -1e-3, (i % 3) as f64 * 1e-4])
                .collect();
            let mut xs = start.clone();
            step_batch(&mut xs, &u, Some(&nu), &p).unwrap();
            for i in 0..n {
                assert_eq!(xs[i], step_projected(start[i], u[i], nu[i], &p));
            }
            let mut ys = start.clone();
            step_batch(&mut ys, &u, None, &p).unwrap();
            for i in 0..n {
                assert_eq!(ys[i], step_projected(start[i], u[i], [0.0; 3], &p));
            }
        }
    }

    #[test]
    fn batch_rejects_mismatched_lengths() {
        let mut xs = vec![[0.0; 3]; 3];
        let err = step_batch(&mut xs, &[[0.0; 2]; 2], None, &RobotParams::default()).unwrap_err();
        assert_eq!(
            err,
            DynamicsError::LengthMismatch {
                what: "inputs",
                expected: 3,
                got: 2
            }
        );
    }

    #[test]
    fn simulator_is_reproducible_and_thread_independent() {
        let p = RobotParams::default();
        for n in [3, PAR_THRESHOLD] {
            let u = inputs(n);
            let run = |seed| {
                let mut s = Simulator::new(p, n, seed).unwrap();
                for _ in 0..5 {
                    s.step(&u, true).unwrap();
                }
                s.states().to_vec()
            };
            let (a, b, c) = (run(11), run(11), run(12));
            assert_eq!(a, b);
            assert_ne!(a, c);
            // Robot i alone reproduces its trajectory: its stream does not depend on the others.
            let mut solo = NoiseSource::new(11, (n - 1) as u64, p.noise_bound);
            let mut x = [0.0; 3];
            for _ in 0..5 {
                x = step_projected(x, u[n - 1], solo.sample(), &p);
            }
            assert_eq!(x, a[n - 1]);
        }
    }

    #[test]
    fn simulator_noise_stays_within_bound() {
        let p = RobotParams::default();
        let mut s = Simulator::new(p, 50, 5).unwrap();
        let start: Vec<State> = (0..50).map(|i| [i as f64, 0.0, 0.1 * i as f64]).collect();
        s.set_states(&start).unwrap();
        let u = inputs(50);
        s.step(&u, true).unwrap();
        for i in 0..50 {
            let clean = step(
                start[i],
                crate::dynamics::project_input(u[i], &p),
                [0.0; 3],
                1.0,
            );
            for (got, want) in s.states()[i].iter().zip(clean) {
                assert!((got - want).abs() <= p.noise_bound + 1e-15);
            }
        }
        s.reseed(5);
        assert!(s.set_states(&start[..3]).is_err());
    }
}
