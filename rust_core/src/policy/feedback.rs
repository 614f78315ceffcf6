//! Glue: a loaded [`Skill`] with its built-in observation transform as a
//! [`crate::reach::FeedbackLaw`] (state → physical input, before `Proj_U`), with the sound
//! Lipschitz bound of [`Skill::lipschitz_state_to_input`] over the workspace, and the check that
//! the skill fits the robot and workspace it is asked to drive
//! ([`FeedbackLaw::check_system`]). The law evaluates the network in its [`NetworkPrecision`]
//! (`f64` unless [`SkillLaw::with_precision`] says otherwise).

use std::sync::Arc;

use rayon::prelude::*;

use super::observation::PositionBox;
use super::simd::{active_kernel, Kernel};
use super::{NetworkPrecision, PolicyError, Skill};
use crate::dynamics::{Input, RobotParams, State};
use crate::geometry::Layout;
use crate::proof::{LocalBound, LocalGrid, ProvableSkill};
use crate::reach::{FeedbackLaw, ReachError, ReachSet, Scaling};

/// States per call evaluated on the calling thread (the engine's chunks are this size); longer
/// batches are split over the rayon pool.
pub const PARALLEL_ABOVE: usize = 8192;

/// A skill driving the closed loop.
#[derive(Debug, Clone)]
pub struct SkillLaw {
    skill: Arc<Skill>,
    u_max: [f64; 2],
    domain: PositionBox,
    lipschitz: f64,
    name: String,
    precision: NetworkPrecision,
    kernel: Kernel,
}

impl SkillLaw {
    /// The law of `skill` with input bounds `u_max` (the robot's, checked here), its Lipschitz
    /// bound taken over states whose position lies in `domain` (the workspace); the network in
    /// `f64` on the configured SIMD path ([`super::SimdPath::active`], whose error this returns).
    pub fn new(
        name: &str,
        skill: Arc<Skill>,
        u_max: [f64; 2],
        domain: &PositionBox,
    ) -> Result<Self, PolicyError> {
        let lipschitz = skill.lipschitz_state_to_input(domain, u_max)?.total;
        let kernel = active_kernel()?;
        Ok(Self {
            skill,
            u_max,
            domain: *domain,
            lipschitz,
            name: name.to_string(),
            precision: NetworkPrecision::F64,
            kernel,
        })
    }

    /// The same law with the network evaluated in `precision`.
    pub fn with_precision(self, precision: NetworkPrecision) -> Self {
        Self { precision, ..self }
    }

    /// The precision the network is evaluated in.
    pub fn precision(&self) -> NetworkPrecision {
        self.precision
    }

    /// The skill.
    pub fn skill(&self) -> &Skill {
        &self.skill
    }
}

impl FeedbackLaw for SkillLaw {
    /// Non-finite states (which the engine never passes) yield NaN inputs, which the engine
    /// reports as an error instead of panicking. The states are read in place, with no
    /// allocation per call ([`Skill::inputs_into`]).
    /// A batch longer than [`PARALLEL_ABOVE`] (a caller that does not split the work) is cut
    /// into chunks of that size on the rayon pool.
    fn inputs(&self, states: &[State], out: &mut [Input]) {
        let run = |xs: &[State], us: &mut [Input]| {
            if self
                .skill
                .inputs_into(self.kernel, xs, self.u_max, self.precision, us)
                .is_err()
            {
                us.fill([f64::NAN; 2]);
            }
        };
        if states.len() <= PARALLEL_ABOVE {
            run(states, out);
        } else {
            states
                .par_chunks(PARALLEL_ABOVE)
                .zip(out.par_chunks_mut(PARALLEL_ABOVE))
                .for_each(|(xs, us)| run(xs, us));
        }
    }

    /// The spectral-norm bound in `f64`; `None` in `f32`, whose rounded evaluation is not the
    /// exact map the bound is about (so step mode reports no finite-sample bound for it).
    fn lipschitz_bound(&self) -> Option<f64> {
        (self.precision == NetworkPrecision::F64 && self.lipschitz.is_finite())
            .then_some(self.lipschitz)
    }

    /// The proof engine's local bound (`crate::proof::lipschitz`) in `f64`; `None` in `f32`
    /// (as for the global bound) or when the engine has no relaxation for the skill.
    fn local_lipschitz(
        &self,
        robot: &RobotParams,
        scaling: &Scaling,
        set: &ReachSet,
        grid: LocalGrid,
    ) -> Option<LocalBound> {
        if self.precision != NetworkPrecision::F64 {
            return None;
        }
        let prov = ProvableSkill::new(&self.skill, robot).ok()?;
        let b = prov.local_lipschitz_set(set, grid, scaling);
        b.lipschitz.is_finite().then_some(b)
    }

    fn name(&self) -> &str {
        &self.name
    }

    /// Exact only in `f64`: an `f32` network is a rounded evaluation of the map.
    fn exact(&self) -> bool {
        self.precision == NetworkPrecision::F64
    }

    /// The skill must have been set up for this robot and workspace: its input scaling is the
    /// robot's `(u1_max, u2_max)`, its Lipschitz bound was taken over a domain containing the
    /// workspace, its
    /// observation's goal point lies in the workspace, and its goal is a region of the layout.
    fn check_system(&self, robot: &RobotParams, layout: &Layout) -> Result<(), ReachError> {
        let mismatch = |field: &str, value: String, expected: String| {
            Err(ReachError::LawMismatch {
                law: self.name.clone(),
                field: field.to_string(),
                value,
                expected,
            })
        };
        let robot_u = [robot.u1_max, robot.u2_max];
        if self.u_max != robot_u {
            return mismatch(
                "input scaling (u1_max, u2_max)",
                format!("{:?}", self.u_max),
                format!("the robot's input bounds are {robot_u:?}"),
            );
        }
        let ws = layout.workspace();
        let [x0, x1, y0, y1] = ws.bounds();
        let d = self.domain;
        if !(d.xmin <= x0 && x1 <= d.xmax && d.ymin <= y0 && y1 <= d.ymax) {
            return mismatch(
                "Lipschitz domain (xmin, xmax, ymin, ymax)",
                format!("{:?}", (d.xmin, d.xmax, d.ymin, d.ymax)),
                format!(
                    "it must contain the workspace {:?} for the bound to hold there",
                    (x0, x1, y0, y1)
                ),
            );
        }
        let meta = self.skill.metadata();
        let g = meta.observation.goal;
        if !ws.contains(g, 0.0) {
            return mismatch(
                &format!(
                    "observation.params (goal_x, goal_y) of `{}`",
                    meta.observation.id
                ),
                format!("{:?}", (g[0], g[1])),
                format!(
                    "the goal point must lie in the workspace {:?}",
                    (x0, x1, y0, y1)
                ),
            );
        }
        if layout.region_index(&meta.goal).is_err() {
            return mismatch(
                "goal",
                format!("{:?}", meta.goal),
                format!(
                    "the goal must be a region of the layout ({})",
                    layout.region_names().join(", ")
                ),
            );
        }
        Ok(())
    }
}
