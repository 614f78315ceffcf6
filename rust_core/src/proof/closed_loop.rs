//! The closed loop of one skill on affine forms: observation `goal_relative_v1` → normalisation
//! (clipped) → MLP (ReLU or tanh) → action post-processing (clip, or tanh squash and rescaling)
//! → scaling to physical inputs → input projection `Proj_U` → the exact unicycle step of
//! [`crate::dynamics::unicycle`] (noise is added by [`super::piece`] as exact generators).
//! The maps are those of [`crate::policy`] and [`crate::dynamics`], read from the skill's own
//! metadata and weights; only their relaxations live here.

use std::time::Instant;

use super::affine::{add, affine, lincomb, mul, scale_interval, Aff, Domain};
use super::error::{ProofError, Unsupported};
use super::relax::{clip, relu, tanh};
use super::round::{down, up};
use super::trig::{cos_sin, sinc};
use crate::dynamics::RobotParams;
use crate::observation::GOAL_RELATIVE_V1;
use crate::policy::{ActionKind, Activation, Skill};

/// Seconds spent per stage of the closed loop (accumulated).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimes {
    /// Observation transform and normalisation.
    pub observation: f64,
    /// The network.
    pub network: f64,
    /// Post-processing, scaling, projection and the unicycle step.
    pub dynamics: f64,
    /// Substitution into the piece, noise generators, order reduction.
    pub piece: f64,
    /// Projections and guard checks.
    pub guards: f64,
}

impl StageTimes {
    /// Adds `other` to `self`.
    pub fn add(&mut self, other: &StageTimes) {
        self.observation += other.observation;
        self.network += other.network;
        self.dynamics += other.dynamics;
        self.piece += other.piece;
        self.guards += other.guards;
    }
}

#[derive(Debug, Clone)]
pub(super) struct Norm {
    pub(super) mean: Vec<f64>,
    /// Bounds of `1 / sqrt(var + ε)`.
    pub(super) scale: Vec<(f64, f64)>,
    pub(super) clip: f64,
}

#[derive(Debug, Clone)]
pub(super) struct DenseLayer {
    pub(super) weight: Vec<f64>,
    pub(super) bias: Vec<f64>,
    pub(super) rows: usize,
    pub(super) cols: usize,
}

/// Enclosures of the closed loop's intermediate values over a piece, recorded by
/// [`ProvableSkill::ranges`] from the same affine forms as [`ProvableSkill::image`] (what the
/// local Lipschitz bounds of [`super::lipschitz`] read the slopes of the non-linear maps from).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoopRanges {
    /// The rotated goal offset `(b_x, b_y)` of the observation.
    pub offset: Vec<(f64, f64)>,
    /// The normalised observation before its clip (empty without normalisation).
    pub normalised: Vec<(f64, f64)>,
    /// Every layer's pre-activation (the last one: the network's output before the action map).
    pub pre: Vec<Vec<(f64, f64)>>,
    /// The physical inputs before `Proj_U`.
    pub scaled: Vec<(f64, f64)>,
    /// The physical inputs after `Proj_U`.
    pub inputs: Vec<(f64, f64)>,
    /// Hidden neurons whose pre-activation range straddles the kink (ReLU) or 0 (tanh).
    pub straddling: usize,
}

/// A skill prepared for sound bounds: its weights, normaliser, action map, goal point, and the
/// robot's input bounds and sampling time.
#[derive(Debug, Clone)]
pub struct ProvableSkill {
    name: String,
    pub(super) layers: Vec<DenseLayer>,
    pub(super) activation: Activation,
    pub(super) norm: Option<Norm>,
    pub(super) action: ActionKind,
    pub(super) low: Vec<f64>,
    pub(super) high: Vec<f64>,
    pub(super) goal: [f64; 2],
    pub(super) u_max: [f64; 2],
    pub(super) tau: f64,
}

impl ProvableSkill {
    /// Prepares `skill` for the robot `robot`. A transform other than `goal_relative_v1` is a
    /// [`ProofError::NoRelaxation`] naming it; every [`Activation`] and [`ActionKind`] the
    /// format knows has a relaxation.
    pub fn new(skill: &Skill, robot: &RobotParams) -> Result<Self, ProofError> {
        let meta = skill.metadata();
        let name = meta.goal.clone();
        if meta.observation.id != GOAL_RELATIVE_V1 {
            return Err(ProofError::NoRelaxation {
                skill: name,
                what: Unsupported::Observation,
                name: meta.observation.id.clone(),
                supported: GOAL_RELATIVE_V1.into(),
            });
        }
        // Every activation and action kind of the format has a relaxation; the matches are
        // exhaustive, so a new variant must add one here before it compiles.
        match skill.mlp().activation() {
            Activation::Relu | Activation::Tanh => {}
        }
        match meta.action.kind {
            ActionKind::Clip | ActionKind::TanhSquash => {}
        }
        let mlp = skill.mlp();
        if mlp.input_dim() != 6 || mlp.output_dim() != 2 {
            return Err(ProofError::Shape {
                skill: name,
                reason: format!(
                    "network {:?}: the pipeline needs 6 inputs and 2 outputs",
                    mlp.layer_sizes()
                ),
            });
        }
        let layers = mlp
            .layers()
            .iter()
            .map(|l| DenseLayer {
                weight: l.weight().to_vec(),
                bias: l.bias().to_vec(),
                rows: l.out_dim(),
                cols: l.in_dim(),
            })
            .collect();
        let norm = meta.observation.normalize.as_ref().map(|n| Norm {
            mean: n.mean.clone(),
            scale: n
                .var
                .iter()
                .map(|v| {
                    let s = v + n.epsilon;
                    let (s_lo, s_hi) = (down(down(s).max(0.0).sqrt()), up(up(s).sqrt()));
                    (down(1.0 / s_hi), up(1.0 / s_lo))
                })
                .collect(),
            clip: n.clip,
        });
        Ok(ProvableSkill {
            name,
            layers,
            activation: mlp.activation(),
            norm,
            action: meta.action.kind,
            low: meta.action.low.clone(),
            high: meta.action.high.clone(),
            goal: meta.observation.goal,
            u_max: [robot.u1_max, robot.u2_max],
            tau: robot.tau,
        })
    }

    /// The skill's name (its goal region).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The hidden activation.
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// The next state (without noise) as three affine forms over the domain `dom` of
    /// `δ = x − centre`; returns them with the number of fresh symbols created and the number
    /// of straddling hidden neurons.
    pub fn image(
        &self,
        centre: [f64; 3],
        dom: &Domain,
        times: &mut StageTimes,
    ) -> ([Aff; 3], usize, usize) {
        self.image_recorded(centre, dom, times, None)
    }

    /// The enclosures of the intermediate values over the domain `dom` of `δ = x − centre`
    /// (see [`LoopRanges`]).
    pub fn ranges(&self, centre: [f64; 3], dom: &Domain) -> LoopRanges {
        let mut rec = LoopRanges::default();
        let (_, _, straddling) =
            self.image_recorded(centre, dom, &mut StageTimes::default(), Some(&mut rec));
        rec.straddling = straddling;
        rec
    }

    fn image_recorded(
        &self,
        centre: [f64; 3],
        dom: &Domain,
        times: &mut StageTimes,
        mut rec: Option<&mut LoopRanges>,
    ) -> ([Aff; 3], usize, usize) {
        let t0 = Instant::now();
        let mut fresh = 0usize;
        let x = [0, 1, 2].map(|i| Aff::state(i, centre[i]));
        let (c, s) = cos_sin(&x[2], dom, &mut fresh);
        let dx = affine(&x[0], -1.0, self.goal[0], dom);
        let dy = affine(&x[1], -1.0, self.goal[1], dom);
        let cdx = mul(&c, &dx, dom, &mut fresh);
        let sdy = mul(&s, &dy, dom, &mut fresh);
        let sdx = mul(&s, &dx, dom, &mut fresh);
        let cdy = mul(&c, &dy, dom, &mut fresh);
        let bx = add(&cdx, &sdy, dom);
        let by = lincomb(&[-1.0, 1.0], &[&sdx, &cdy], 0.0, dom);
        if let Some(r) = rec.as_deref_mut() {
            r.offset = vec![bx.range(dom), by.range(dom)];
        }
        let mut h: Vec<Aff> = vec![x[0].clone(), x[1].clone(), c, s, bx, by];
        if let Some(n) = &self.norm {
            h = h
                .iter()
                .enumerate()
                .map(|(i, o)| {
                    let centred = affine(o, 1.0, -n.mean[i], dom);
                    let (k_lo, k_hi) = n.scale[i];
                    let z = scale_interval(&centred, k_lo, k_hi, dom);
                    if let Some(r) = rec.as_deref_mut() {
                        r.normalised.push(z.range(dom));
                    }
                    clip(&z, -n.clip, n.clip, dom, &mut fresh)
                })
                .collect();
        }
        let t1 = Instant::now();
        let mut straddling = 0usize;
        for (li, layer) in self.layers.iter().enumerate() {
            let refs: Vec<&Aff> = h.iter().collect();
            let mut next: Vec<Aff> = (0..layer.rows)
                .map(|i| {
                    let w = &layer.weight[i * layer.cols..(i + 1) * layer.cols];
                    lincomb(w, &refs, layer.bias[i], dom)
                })
                .collect();
            if let Some(r) = rec.as_deref_mut() {
                r.pre.push(next.iter().map(|a| a.range(dom)).collect());
            }
            if li + 1 < self.layers.len() {
                next = next
                    .iter()
                    .map(|a| {
                        let before = fresh;
                        let y = match self.activation {
                            Activation::Relu => relu(a, dom, &mut fresh),
                            Activation::Tanh => tanh(a, dom, &mut fresh),
                        };
                        if fresh > before {
                            straddling += 1;
                        }
                        y
                    })
                    .collect();
            }
            h = next;
        }
        let t2 = Instant::now();
        let mut u: Vec<Aff> = h
            .iter()
            .enumerate()
            .map(|(i, z)| {
                let (lo, hi) = (self.low[i], self.high[i]);
                let a = match self.action {
                    ActionKind::Clip => clip(z, lo, hi, dom, &mut fresh),
                    ActionKind::TanhSquash => {
                        // lo + (hi − lo)/2 · (tanh z + 1)
                        let t = affine(&tanh(z, dom, &mut fresh), 1.0, 1.0, dom);
                        let k = scale_interval(&t, 0.5 * down(hi - lo), 0.5 * up(hi - lo), dom);
                        affine(&k, 1.0, lo, dom)
                    }
                };
                let scaled = affine(&a, self.u_max[i], 0.0, dom);
                let u = clip(&scaled, -self.u_max[i], self.u_max[i], dom, &mut fresh);
                if let Some(r) = rec.as_deref_mut() {
                    r.scaled.push(scaled.range(dom));
                    r.inputs.push(u.range(dom));
                }
                u
            })
            .collect();
        let u2 = u.pop().expect("two inputs");
        let u1 = u.pop().expect("two inputs");
        // The exact step: z = u2·τ/2, L = u1·τ·sinc z, φ = θ + z.
        let z = affine(&u2, 0.5 * self.tau, 0.0, dom);
        let sz = sinc(&z, dom, &mut fresh);
        let len = mul(&affine(&u1, self.tau, 0.0, dom), &sz, dom, &mut fresh);
        let phi = add(&x[2], &z, dom);
        let (cp, sp) = cos_sin(&phi, dom, &mut fresh);
        let nx = add(&x[0], &mul(&len, &cp, dom, &mut fresh), dom);
        let ny = add(&x[1], &mul(&len, &sp, dom, &mut fresh), dom);
        let nt = lincomb(&[1.0, self.tau], &[&x[2], &u2], 0.0, dom);
        let t3 = Instant::now();
        times.observation += (t1 - t0).as_secs_f64();
        times.network += (t2 - t1).as_secs_f64();
        times.dynamics += (t3 - t2).as_secs_f64();
        ([nx, ny, nt], fresh, straddling)
    }
}
