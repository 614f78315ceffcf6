//! Glue: a loaded [`Skill`] with its built-in observation transform as a
//! [`crate::reach::FeedbackLaw`] (state → physical input, before `Proj_U`), with the sound
//! Lipschitz bound of [`Skill::lipschitz_state_to_input`] over the workspace.

use std::sync::Arc;

use super::observation::PositionBox;
use super::{PolicyError, Skill};
use crate::dynamics::{Input, State};
use crate::reach::FeedbackLaw;

/// A skill driving the closed loop.
#[derive(Debug, Clone)]
pub struct SkillLaw {
    skill: Arc<Skill>,
    u_max: [f64; 2],
    lipschitz: f64,
    name: String,
}

impl SkillLaw {
    /// The law of `skill` with input bounds `u_max` (the robot's), its Lipschitz bound taken over
    /// states whose position lies in `domain` (the workspace).
    pub fn new(
        name: &str,
        skill: Arc<Skill>,
        u_max: [f64; 2],
        domain: &PositionBox,
    ) -> Result<Self, PolicyError> {
        let lipschitz = skill.lipschitz_state_to_input(domain, u_max)?.total;
        Ok(Self {
            skill,
            u_max,
            lipschitz,
            name: name.to_string(),
        })
    }

    /// The skill.
    pub fn skill(&self) -> &Skill {
        &self.skill
    }
}

impl FeedbackLaw for SkillLaw {
    /// Non-finite states (which the engine never passes) yield NaN inputs, which the engine
    /// reports as an error instead of panicking.
    fn inputs(&self, states: &[State], out: &mut [Input]) {
        let flat: Vec<f64> = states.iter().flatten().copied().collect();
        match self.skill.skill_action(&flat, self.u_max) {
            Ok(u) => {
                for (o, row) in out.iter_mut().zip(u.chunks_exact(2)) {
                    *o = [row[0], row[1]];
                }
            }
            Err(_) => out.fill([f64::NAN; 2]),
        }
    }

    fn lipschitz_bound(&self) -> Option<f64> {
        self.lipschitz.is_finite().then_some(self.lipschitz)
    }

    fn name(&self) -> &str {
        &self.name
    }
}
