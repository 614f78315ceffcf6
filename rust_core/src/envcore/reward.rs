//! The shaped reward of the reach env.

use serde::{Deserialize, Serialize};

/// Per-step reward: `progress·(d_prev − d)` (d: distance to the goal centroid), `+ reach_bonus`
/// on reaching the goal (shrunk by the radius): on the terminating step when `terminate_on_goal`
/// (also for an episode started inside), else on entering it; `− collision_penalty` on collision,
/// `− time_penalty` always, `+ stay_bonus` per step inside the goal when not terminating on it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RewardConfig {
    /// Weight of the decrease of the distance to the goal centroid.
    pub progress: f64,
    /// Bonus on entering the goal.
    pub reach_bonus: f64,
    /// Penalty on collision.
    pub collision_penalty: f64,
    /// Penalty every step.
    pub time_penalty: f64,
    /// Bonus per step inside the goal (only when `terminate_on_goal` is false).
    pub stay_bonus: f64,
    /// Whether reaching the goal ends the episode.
    pub terminate_on_goal: bool,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            progress: 10.0,
            reach_bonus: 10.0,
            collision_penalty: 10.0,
            time_penalty: 0.01,
            stay_bonus: 0.0,
            terminate_on_goal: true,
        }
    }
}

impl RewardConfig {
    /// Checks that every weight is finite.
    pub fn validate(&self) -> Result<(), super::EnvError> {
        let fields = [
            ("progress", self.progress),
            ("reach_bonus", self.reach_bonus),
            ("collision_penalty", self.collision_penalty),
            ("time_penalty", self.time_penalty),
            ("stay_bonus", self.stay_bonus),
        ];
        for (field, v) in fields {
            if !v.is_finite() {
                return Err(super::EnvError::Config {
                    field,
                    value: v.to_string(),
                    reason: "must be finite",
                });
            }
        }
        Ok(())
    }

    /// The reward of one step: distances before and after, whether the robot is inside the goal
    /// now and was before, and whether it collided.
    #[inline]
    pub fn reward(
        &self,
        d_prev: f64,
        d: f64,
        inside: bool,
        was_inside: bool,
        collided: bool,
    ) -> f64 {
        let mut r = self.progress * (d_prev - d) - self.time_penalty;
        if inside && (self.terminate_on_goal || !was_inside) {
            r += self.reach_bonus;
        }
        if inside && !self.terminate_on_goal {
            r += self.stay_bonus;
        }
        if collided {
            r -= self.collision_penalty;
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reward_terms() {
        let c = RewardConfig::default();
        assert!((c.reward(1.0, 0.8, false, false, false) - (2.0 - 0.01)).abs() < 1e-12);
        assert!((c.reward(1.0, 0.8, true, false, false) - (12.0 - 0.01)).abs() < 1e-12);
        assert!((c.reward(1.0, 1.0, false, false, true) - (-10.01)).abs() < 1e-12);
        // Terminating on the goal: the bonus even when the episode started inside.
        assert!((c.reward(0.0, 0.0, true, true, false) - (10.0 - 0.01)).abs() < 1e-12);
        let stay = RewardConfig {
            stay_bonus: 0.5,
            terminate_on_goal: false,
            ..c
        };
        // Entering: bonus + stay; staying: stay only.
        assert!((stay.reward(0.1, 0.1, true, false, false) - (10.5 - 0.01)).abs() < 1e-12);
        assert!((stay.reward(0.1, 0.1, true, true, false) - (0.5 - 0.01)).abs() < 1e-12);
        assert!(RewardConfig {
            progress: f64::NAN,
            ..c
        }
        .validate()
        .is_err());
    }
}
