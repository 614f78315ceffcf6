//! The online monitor of N robots: at step `t` it checks every robot that has not yet fired
//! against R̄_t, records the first departure ([`Alarm`]) and from then on replaces that robot's
//! inputs by the fallback: stop (zero linear and angular velocity).
//!
//! Steps the tube does not certify (before its first or after its last step) are not checked, so
//! a robot that finishes the certified horizon inside every set never fires.

use std::sync::Arc;

use rayon::prelude::*;

use super::tube::{Alarm, CertifiedTube, Check};
use super::{check_finite, MonitorError, PAR_THRESHOLD};
use crate::dynamics::{Input, State};

/// The online runtime-assurance monitor of N robots over one certified tube.
#[derive(Debug, Clone)]
pub struct Monitor {
    tube: Arc<CertifiedTube>,
    alarms: Vec<Option<Alarm>>,
}

impl Monitor {
    /// A monitor of `num_robots` robots, none fired.
    pub fn new(tube: Arc<CertifiedTube>, num_robots: usize) -> Self {
        Self {
            tube,
            alarms: vec![None; num_robots],
        }
    }

    /// The tube.
    pub fn tube(&self) -> &CertifiedTube {
        &self.tube
    }

    /// Number of robots.
    pub fn num_robots(&self) -> usize {
        self.alarms.len()
    }

    /// The first departure of every robot so far (`None`: not fired).
    pub fn alarms(&self) -> &[Option<Alarm>] {
        &self.alarms
    }

    /// Whether robot `i` has fired (out of range: `false`).
    pub fn fired(&self, i: usize) -> bool {
        self.alarms.get(i).is_some_and(|a| a.is_some())
    }

    /// Clears every alarm (a new episode).
    pub fn reset(&mut self) {
        self.alarms.iter_mut().for_each(|a| *a = None);
    }

    /// Checks the states at step `t` (one row per robot) of the robots that have not fired, and
    /// records the new departures. Returns how many robots fired at this step.
    pub fn observe(&mut self, t: usize, states: &[State]) -> Result<usize, MonitorError> {
        if states.len() != self.alarms.len() {
            return Err(MonitorError::LengthMismatch {
                what: "states",
                expected: self.alarms.len(),
                got: states.len(),
            });
        }
        check_finite("states", states)?;
        let tube = &*self.tube;
        let one = |alarm: &mut Option<Alarm>, x: &State| -> usize {
            if alarm.is_some() {
                return 0;
            }
            match tube.check(t, *x) {
                Check::Outside(distance) => {
                    *alarm = Some(Alarm { step: t, distance });
                    1
                }
                Check::Inside | Check::Unchecked => 0,
            }
        };
        let fired = if states.len() >= PAR_THRESHOLD {
            self.alarms
                .par_iter_mut()
                .zip(states.par_iter())
                .map(|(a, x)| one(a, x))
                .sum()
        } else {
            self.alarms
                .iter_mut()
                .zip(states)
                .map(|(a, x)| one(a, x))
                .sum()
        };
        Ok(fired)
    }

    /// The fallback: sets the inputs of every fired robot to zero (stop); the others pass.
    pub fn apply_fallback(&self, inputs: &mut [Input]) -> Result<(), MonitorError> {
        if inputs.len() != self.alarms.len() {
            return Err(MonitorError::LengthMismatch {
                what: "inputs",
                expected: self.alarms.len(),
                got: inputs.len(),
            });
        }
        for (u, a) in inputs.iter_mut().zip(&self.alarms) {
            if a.is_some() {
                *u = [0.0, 0.0];
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{step_projected, RobotParams};
    use crate::reach::{BoxSet, Hull, PaddedHull, ReachSet, Scaling};

    /// A tube of padded point-hulls around a straight nominal trajectory: R̄_t is the segment
    /// from `c_t − (0.01, 0, 0)` to `c_t + (0.01, 0, 0)` padded by `eps`, `c_t = (0.2 t, 0, 0)`.
    fn straight_tube(steps: usize, eps: f64) -> CertifiedTube {
        let s = Scaling::default();
        let mut sets = vec![ReachSet::Box(
            BoxSet::new([-0.01, -0.01, -0.01], [0.01, 0.01, 0.01]).unwrap(),
        )];
        for t in 1..=steps {
            let c = 0.2 * t as f64;
            let hull = Hull::of_points(&[[c - 0.01, 0.0, 0.0], [c + 0.01, 0.0, 0.0]]).unwrap();
            sets.push(ReachSet::Padded(PaddedHull::new(hull, eps, s).unwrap()));
        }
        CertifiedTube::new(sets, 0, s).unwrap()
    }

    #[test]
    fn fires_exactly_at_the_first_departure_and_never_inside() {
        let steps = 20;
        let eps = 0.03;
        let tube = Arc::new(straight_tube(steps, eps));
        // Robot 0 follows the centre line; robot 1 drifts sideways by 0.004 per step, so its
        // lateral offset 0.004 t leaves the ε-tube (offset > ε) first at t = 8 (0.032 > 0.03,
        // 0.028 ≤ 0.03); robot 2 jumps out at step 13 only, robot 3 stays at 0.029 (inside).
        let mut m = Monitor::new(tube.clone(), 4);
        for t in 0..=steps + 3 {
            let c = 0.2 * t.min(steps) as f64;
            let x = [
                [c, 0.0, 0.0],
                [c, 0.004 * t as f64, 0.0],
                [c, if t == 13 { 0.5 } else { 0.0 }, 0.0],
                [c, if t == 0 { 0.0 } else { 0.029 }, 0.0],
            ];
            let before: Vec<bool> = (0..4).map(|i| m.fired(i)).collect();
            let fired = m.observe(t, &x).unwrap();
            let expect_new = [false, t == 8, t == 13, false];
            let new: Vec<bool> = (0..4).map(|i| m.fired(i) && !before[i]).collect();
            assert_eq!(new, expect_new, "step {t}");
            assert_eq!(fired, expect_new.iter().filter(|b| **b).count());
        }
        let a = m.alarms();
        assert!(a[0].is_none() && a[3].is_none());
        let a1 = a[1].unwrap();
        assert_eq!(a1.step, 8);
        assert!(
            (a1.distance - (0.032 - eps)).abs() < 1e-12,
            "{}",
            a1.distance
        );
        let a2 = a[2].unwrap();
        assert_eq!(a2.step, 13);
        assert!((a2.distance - (0.5 - eps)).abs() < 1e-12);
        m.reset();
        assert!(m.alarms().iter().all(|a| a.is_none()));
    }

    #[test]
    fn fallback_stops_fired_robots_only_and_the_robot_then_stays() {
        let tube = Arc::new(straight_tube(5, 0.03));
        let mut m = Monitor::new(tube, 2);
        m.observe(1, &[[0.2, 0.0, 0.0], [0.2, 0.1, 0.0]]).unwrap();
        let mut u = vec![[0.2, 0.1], [0.2, -0.1]];
        m.apply_fallback(&mut u).unwrap();
        assert_eq!(u, vec![[0.2, 0.1], [0.0, 0.0]]);
        // Zero inputs: the robot does not move (up to the noise).
        let p = RobotParams::default();
        let x = [0.2, 0.1, 0.3];
        assert_eq!(step_projected(x, u[1], [0.0; 3], &p), x);
        assert!(m.apply_fallback(&mut u[..1]).is_err());
    }

    #[test]
    fn observe_validates_its_arguments() {
        let mut m = Monitor::new(Arc::new(straight_tube(3, 0.03)), 2);
        assert_eq!(
            m.observe(0, &[[0.0; 3]]).unwrap_err(),
            MonitorError::LengthMismatch {
                what: "states",
                expected: 2,
                got: 1
            }
        );
        assert!(matches!(
            m.observe(0, &[[0.0; 3], [f64::NAN, 0.0, 0.0]]),
            Err(MonitorError::NonFinite { row: 1, .. })
        ));
    }

    #[test]
    fn parallel_and_serial_paths_agree() {
        let tube = Arc::new(straight_tube(4, 0.03));
        let n = PAR_THRESHOLD + 5;
        let states: Vec<State> = (0..n)
            .map(|i| [0.4, 0.0005 + 0.001 * (i % 60) as f64, 0.0])
            .collect();
        let mut big = Monitor::new(tube.clone(), n);
        big.observe(2, &states).unwrap();
        for (i, x) in states.iter().enumerate() {
            let mut one = Monitor::new(tube.clone(), 1);
            one.observe(2, &[*x]).unwrap();
            assert_eq!(big.alarms()[i], one.alarms()[0]);
        }
        // Offsets 0.0305 .. 0.0595 fire: 30 of every 60.
        let fired = big.alarms().iter().filter(|a| a.is_some()).count();
        let expect = (0..n).filter(|i| i % 60 >= 30).count();
        assert_eq!(fired, expect);
    }
}
