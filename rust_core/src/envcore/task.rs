//! [`TaskCore`]: one robot in the scenario with no built-in goal, for evaluating task policies:
//! stepping, labelling (targets shrunk, obstacles inflated by the radius) and collision with the
//! obstacles.

use super::{action_to_input, noise_stream, EnvError};
use crate::dynamics::{step_projected, NoiseSource, State};
use crate::geometry::Label;
use crate::scenario::Scenario;

/// What one step produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskStep {
    /// The new state.
    pub state: State,
    /// `L(x)` by kind ([`crate::geometry::Layout::label_by_kind`]).
    pub label: Label,
    /// Collision with the obstacles (inflated) or the workspace boundary.
    pub collided: bool,
}

/// One robot (see the module docs).
#[derive(Debug, Clone)]
pub struct TaskCore {
    scenario: Scenario,
    state: State,
    noise: NoiseSource,
    with_noise: bool,
}

impl TaskCore {
    /// A robot at the origin, noise from stream 0 of `seed`.
    pub fn new(scenario: &Scenario, seed: u64, with_noise: bool) -> Result<Self, EnvError> {
        Ok(Self {
            noise: NoiseSource::new(seed, noise_stream(0), scenario.robot().noise_bound),
            scenario: scenario.clone(),
            state: [0.0; 3],
            with_noise,
        })
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The current state.
    pub fn state(&self) -> State {
        self.state
    }

    /// Restarts the noise stream from `seed`.
    pub fn seed(&mut self, seed: u64) {
        self.noise.reseed(seed, noise_stream(0));
    }

    /// Places the robot at `state`.
    pub fn reset(&mut self, state: State) -> State {
        self.state = state;
        state
    }

    /// The label and collision flag of the current state.
    pub fn observe(&self) -> (Label, bool) {
        let p = [self.state[0], self.state[1]];
        let r = self.scenario.robot().radius;
        (
            self.scenario.layout().label_by_kind(p, r),
            self.scenario.in_collision(p, self.scenario.obstacle_mask()),
        )
    }

    /// One step with an action in `[−1, 1]²`.
    pub fn step(&mut self, action: [f64; 2]) -> TaskStep {
        let params = *self.scenario.robot();
        let nu = if self.with_noise {
            self.noise.sample()
        } else {
            [0.0; 3]
        };
        self.state = step_projected(self.state, action_to_input(action, &params), nu, &params);
        let (label, collided) = self.observe();
        TaskStep {
            state: self.state,
            label,
            collided,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_and_collisions_along_a_straight_run() {
        let s = Scenario::builtin("paper").unwrap();
        let mut t = TaskCore::new(&s, 0, false).unwrap();
        // From below l3 heading +y at full speed: enters l3 shrunk (y >= 1.5) at step 2.
        t.reset([2.6, 1.1, std::f64::consts::FRAC_PI_2]);
        let l3 = s.mask_of(&["l3"]).unwrap();
        let a = t.step([1.0, 0.0]);
        assert_eq!(a.label, 0);
        let b = t.step([1.0, 0.0]);
        assert_eq!(b.label, l3);
        assert!(!b.collided);
        assert!((b.state[1] - 1.54).abs() < 1e-12);
        // Into the wall.
        t.reset([4.95, 2.0, 0.0]);
        assert!(t.step([1.0, 0.0]).collided);
        // Noise: same seed, same run.
        let run = |seed| {
            let mut c = TaskCore::new(&s, seed, true).unwrap();
            c.reset([1.0, 1.0, 0.0]);
            (0..5).map(|_| c.step([0.5, 0.2]).state).collect::<Vec<_>>()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }
}
