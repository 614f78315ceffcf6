//! The monitor over recorded trajectories (N robots × T+1 states, `x_0` first): the distance of
//! every state outside its certified set and every robot's first departure, in parallel over
//! robots. The same decision as the online [`super::Monitor`] on the same states.

use rayon::prelude::*;

use super::tube::{Alarm, CertifiedTube, Check};
use super::{check_finite, MonitorError, PAR_THRESHOLD};
use crate::dynamics::State;

fn checked_rows(trajectories: &[State], num_robots: usize) -> Result<usize, MonitorError> {
    let steps = trajectories.len().checked_div(num_robots).unwrap_or(0);
    if steps * num_robots != trajectories.len() || (num_robots > 0 && steps == 0) {
        return Err(MonitorError::LengthMismatch {
            what: "trajectories",
            expected: num_robots * steps.max(1),
            got: trajectories.len(),
        });
    }
    check_finite("trajectories", trajectories)?;
    Ok(steps)
}

fn per_robot<T: Send>(
    trajectories: &[State],
    steps: usize,
    f: impl Fn(&[State]) -> T + Sync + Send,
) -> Vec<T> {
    if steps == 0 {
        return Vec::new();
    }
    if trajectories.len() / steps >= PAR_THRESHOLD {
        trajectories.par_chunks(steps).map(f).collect()
    } else {
        trajectories.chunks(steps).map(f).collect()
    }
}

/// For `num_robots` trajectories stored robot-major in `trajectories` (robot `i`'s state at step
/// `t` at row `i·S + t`, `S` states per robot), the distance of every state outside R̄_t:
/// 0 inside, > 0 outside, NaN where the step is not certified. Robot-major, like the input.
pub fn distances_outside(
    tube: &CertifiedTube,
    trajectories: &[State],
    num_robots: usize,
) -> Result<Vec<f64>, MonitorError> {
    let steps = checked_rows(trajectories, num_robots)?;
    let rows = per_robot(trajectories, steps, |traj| {
        traj.iter()
            .enumerate()
            .map(|(t, x)| match tube.check(t, *x) {
                Check::Inside => 0.0,
                Check::Outside(d) => d,
                Check::Unchecked => f64::NAN,
            })
            .collect::<Vec<f64>>()
    });
    Ok(rows.into_iter().flatten().collect())
}

/// The distance of each of `states` outside R̄_t (0 inside, > 0 outside, NaN when `t` is not
/// certified), in parallel from [`PAR_THRESHOLD`] states.
pub fn distances_outside_at(
    tube: &CertifiedTube,
    t: usize,
    states: &[State],
) -> Result<Vec<f64>, MonitorError> {
    check_finite("states", states)?;
    let one = |x: &State| match tube.check(t, *x) {
        Check::Inside => 0.0,
        Check::Outside(d) => d,
        Check::Unchecked => f64::NAN,
    };
    Ok(if states.len() >= PAR_THRESHOLD {
        states.par_iter().map(one).collect()
    } else {
        states.iter().map(one).collect()
    })
}

/// Every robot's first departure from the tube along its trajectory (layout as in
/// [`distances_outside`]), `None` when it stays inside at every certified step.
pub fn first_departures(
    tube: &CertifiedTube,
    trajectories: &[State],
    num_robots: usize,
) -> Result<Vec<Option<Alarm>>, MonitorError> {
    let steps = checked_rows(trajectories, num_robots)?;
    Ok(per_robot(trajectories, steps, |traj| {
        traj.iter()
            .enumerate()
            .find_map(|(t, x)| match tube.check(t, *x) {
                Check::Outside(distance) => Some(Alarm { step: t, distance }),
                Check::Inside | Check::Unchecked => None,
            })
    }))
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::monitor::Monitor;
    use crate::reach::{Hull, PaddedHull, ReachSet, Scaling};

    /// Balls of radius 0.05 (padded single points) around `(0.1 t, 0, 0)`, t = 0..=10.
    fn tube() -> CertifiedTube {
        let s = Scaling::default();
        let sets = (0..=10)
            .map(|t| {
                let hull = Hull::of_points(&[[0.1 * t as f64, 0.0, 0.0]]).unwrap();
                ReachSet::Padded(PaddedHull::new(hull, 0.05, s).unwrap())
            })
            .collect();
        CertifiedTube::new(sets, 0, s).unwrap()
    }

    /// Robot `i` moves along the centres with lateral offset `a_i·t`, `a_i = 0.0013 i + 0.0007`:
    /// it is outside R̄_t exactly when `a_i·t > 0.05`, at distance `a_i·t − 0.05`.
    fn family(n: usize, steps: usize) -> (Vec<State>, Vec<f64>) {
        let rates: Vec<f64> = (0..n).map(|i| 0.0013 * i as f64 + 0.0007).collect();
        let mut xs = Vec::new();
        for a in &rates {
            for t in 0..steps {
                xs.push([0.1 * t as f64, a * t as f64, 0.0]);
            }
        }
        (xs, rates)
    }

    #[test]
    fn first_departures_match_the_closed_form_and_the_online_monitor() {
        let tube = tube();
        let steps = 14; // beyond the 11 certified steps: the last three are unchecked
        for n in [3, PAR_THRESHOLD + 2] {
            let (xs, rates) = family(n, steps);
            let got = first_departures(&tube, &xs, n).unwrap();
            let dist = distances_outside(&tube, &xs, n).unwrap();
            for t in [0, 5, 12] {
                let at_t: Vec<State> = (0..n).map(|i| xs[i * steps + t]).collect();
                let d = distances_outside_at(&tube, t, &at_t).unwrap();
                for i in 0..n {
                    let want = dist[i * steps + t];
                    assert!(d[i] == want || (d[i].is_nan() && want.is_nan()));
                }
            }
            let mut online = Monitor::new(Arc::new(tube.clone()), n);
            for t in 0..steps {
                let row: Vec<State> = (0..n).map(|i| xs[i * steps + t]).collect();
                online.observe(t, &row).unwrap();
            }
            assert_eq!(online.alarms(), got.as_slice());
            for (i, a) in rates.iter().enumerate() {
                // Brute force over the certified steps.
                let expect = (0..=10).find(|&t| a * t as f64 > 0.05);
                assert_eq!(got[i].map(|al| al.step), expect, "robot {i}, rate {a}");
                if let Some(al) = got[i] {
                    assert!((al.distance - (a * al.step as f64 - 0.05)).abs() < 1e-12);
                }
                for t in 0..steps {
                    let d = dist[i * steps + t];
                    if t > 10 {
                        assert!(d.is_nan());
                    } else {
                        let want = (a * t as f64 - 0.05).max(0.0);
                        assert!((d - want).abs() < 1e-12, "robot {i} step {t}: {d}");
                    }
                }
            }
        }
    }

    #[test]
    fn malformed_trajectories_are_rejected() {
        let tube = tube();
        let xs = vec![[0.0; 3]; 7];
        assert!(matches!(
            first_departures(&tube, &xs, 2),
            Err(MonitorError::LengthMismatch {
                what: "trajectories",
                ..
            })
        ));
        let mut ys = vec![[0.0; 3]; 6];
        ys[4][2] = f64::INFINITY;
        assert!(matches!(
            distances_outside(&tube, &ys, 2),
            Err(MonitorError::NonFinite { row: 4, .. })
        ));
        assert!(first_departures(&tube, &[], 0).unwrap().is_empty());
    }
}
