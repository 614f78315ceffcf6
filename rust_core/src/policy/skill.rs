//! A loaded skill and its batched evaluation: observation (→ normalisation) → MLP →
//! post-processing (→ scaling to physical inputs), plus its Lipschitz bounds and re-encoding.

use rayon::prelude::*;

use super::action::{check_input_bounds, scale_to_inputs, ActionMap};
use super::container::{self, Container, Dtype, RawTensor};
use super::error::{check_finite_input, PolicyError};
use super::format::{SkillMetadata, METADATA_KEY};
use super::lipschitz::{network_bound, NetworkBound};
use super::mlp::{Mlp, BLOCK_ROWS};
use super::normalize::Normalizer;
use super::observation::{ObservationFn, PositionBox};
use super::precision::NetworkPrecision;
use super::simd::{active_kernel, Kernel};
use super::tile::{Element, TileIo};

thread_local! {
    /// [`Skill::inputs_into`]'s per-thread scratch: one block of normalised observations.
    static SCRATCH: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// States observed and normalised at once by [`LawTiles`] (a multiple of every tile height:
/// 16, 32, 24 and 48 rows), so that the per-call costs of the observation's `sin`/`cos` and the
/// normalisation are paid once per block rather than once per tile.
const OBS_BLOCK: usize = 384;

/// [`Skill::inputs_into`]'s pipeline as the network kernel's [`TileIo`]: the states are observed
/// and normalised a block of [`OBS_BLOCK`] at a time into the per-thread scratch, each tile is
/// rounded from it to the network's type straight into the kernel's tile, and each tile of
/// outputs goes through the action map and the input scaling straight into the inputs, so a
/// state is read once and nothing but a block leaves the cache.
struct LawTiles<'a> {
    skill: &'a Skill,
    states: &'a [[f64; 3]],
    out: &'a mut [[f64; 2]],
    u_max: [f64; 2],
    obs: &'a mut Vec<f64>,
    /// The rows `block..block + block_len` are in `obs` (feature-major, stride [`OBS_BLOCK`]).
    block: usize,
    block_len: usize,
    finite: bool,
}

impl LawTiles<'_> {
    /// Observes and normalises the block of states from row `t0` into `obs`.
    fn observe_block(&mut self, t0: usize) {
        let d = self.skill.obs_dim();
        let len = (self.states.len() - t0).min(OBS_BLOCK);
        let states = &self.states[t0..t0 + len];
        // No early exit, so the test vectorises.
        self.finite &= states.iter().fold(true, |ok, s| {
            ok & s[0].is_finite() & s[1].is_finite() & s[2].is_finite()
        });
        self.obs.resize(d * OBS_BLOCK, 0.0);
        self.skill
            .observation
            .observe_columns(states, self.obs, OBS_BLOCK);
        if let Some(n) = &self.skill.normalizer {
            n.apply_columns(self.obs, OBS_BLOCK, len);
        }
        (self.block, self.block_len) = (t0, len);
    }
}

impl<E: Element> TileIo<E> for LawTiles<'_> {
    #[inline(always)]
    fn fill(&mut self, t0: usize, m: usize, t: usize, x: &mut [E]) {
        if t0 < self.block || t0 + m > self.block + self.block_len {
            self.observe_block(t0);
        }
        let r0 = t0 - self.block;
        for (xc, oc) in x.chunks_exact_mut(t).zip(self.obs.chunks_exact(OBS_BLOCK)) {
            for (v, o) in xc[..m].iter_mut().zip(&oc[r0..r0 + m]) {
                *v = E::from_f64(*o);
            }
        }
    }
    #[inline(always)]
    fn emit(&mut self, t0: usize, m: usize, t: usize, y: &[E]) {
        let (y0, y1) = (&y[..m], &y[t..t + m]);
        self.skill.action.inputs_into(
            y0.iter().map(|v| v.to_f64()),
            y1.iter().map(|v| v.to_f64()),
            self.u_max,
            &mut self.out[t0..t0 + m],
        );
    }
}

/// A validated skill: metadata, network, normaliser, action map and observation transform.
pub struct Skill {
    metadata: SkillMetadata,
    mlp: Mlp,
    normalizer: Option<Normalizer>,
    action: ActionMap,
    observation: Box<dyn ObservationFn>,
}

impl std::fmt::Debug for Skill {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Skill")
            .field("goal", &self.metadata.goal)
            .field("layer_sizes", &self.mlp.layer_sizes())
            .field("activation", &self.mlp.activation())
            .field("observation", &self.observation.id())
            .field("action", &self.action.kind())
            .finish()
    }
}

/// Lipschitz bound of `state ↦ physical input` and its factors.
#[derive(Clone, Debug, PartialEq)]
pub struct SkillLipschitz {
    /// Bound of the observation transform over the position box.
    pub observation: f64,
    /// Bound of `observation ↦ physical input` (normalisation, MLP, post-processing, scaling).
    pub network: NetworkBound,
    /// `observation * network.product`.
    pub total: f64,
}

impl Skill {
    /// Assembles a skill from validated parts (see [`super::load::skill_from_container`]).
    pub(crate) fn new(
        metadata: SkillMetadata,
        mlp: Mlp,
        observation: Box<dyn ObservationFn>,
    ) -> Self {
        let normalizer = metadata.observation.normalize.as_ref().map(Normalizer::new);
        let action = ActionMap::new(&metadata.action);
        Skill {
            metadata,
            mlp,
            normalizer,
            action,
            observation,
        }
    }

    /// The metadata document.
    pub fn metadata(&self) -> &SkillMetadata {
        &self.metadata
    }

    /// The network.
    pub fn mlp(&self) -> &Mlp {
        &self.mlp
    }

    /// The built-in observation transform named by the metadata.
    pub fn observation(&self) -> &dyn ObservationFn {
        self.observation.as_ref()
    }

    /// Observation size.
    pub fn obs_dim(&self) -> usize {
        self.mlp.input_dim()
    }

    /// Action size (2).
    pub fn action_dim(&self) -> usize {
        self.mlp.output_dim()
    }

    /// Actions in the action box for row-major `(M, obs_dim)` raw (unnormalised) observations,
    /// exactly what SB3's `predict(normalize_obs(obs), deterministic=True)` returns, with the
    /// network in `f64`. Returns row-major `(M, 2)`.
    pub fn evaluate(&self, observations: &[f64]) -> Result<Vec<f64>, PolicyError> {
        self.evaluate_in(observations, NetworkPrecision::F64)
    }

    /// As [`Skill::evaluate`] with the network evaluated in `precision` (see
    /// [`NetworkPrecision`]).
    pub fn evaluate_in(
        &self,
        observations: &[f64],
        precision: NetworkPrecision,
    ) -> Result<Vec<f64>, PolicyError> {
        let d = self.obs_dim();
        if !observations.len().is_multiple_of(d) {
            return Err(PolicyError::InputShape {
                argument: "observations".into(),
                expected: format!("(M, {d})"),
                found: vec![observations.len()],
            });
        }
        check_finite_input("observations", observations, d)?;
        let kernel = active_kernel()?;
        Ok(
            self.run(kernel, observations, d, None, precision, |x, obs| {
                obs.copy_from_slice(x)
            }),
        )
    }

    /// Physical inputs `u = a ⊙ (u1_max, u2_max)` for row-major `(M, 3)` states, through the
    /// built-in observation transform, with the network in `f64`. Returns row-major `(M, 2)`.
    pub fn skill_action(&self, states: &[f64], u_max: [f64; 2]) -> Result<Vec<f64>, PolicyError> {
        self.skill_action_in(states, u_max, NetworkPrecision::F64)
    }

    /// As [`Skill::skill_action`] with the network evaluated in `precision`.
    pub fn skill_action_in(
        &self,
        states: &[f64],
        u_max: [f64; 2],
        precision: NetworkPrecision,
    ) -> Result<Vec<f64>, PolicyError> {
        self.skill_action_with_in(self.observation.as_ref(), states, u_max, precision)
    }

    /// As [`Skill::skill_action`] with an external observation transform, which must have the id
    /// and dimension the skill was trained with.
    pub fn skill_action_with(
        &self,
        obs_fn: &dyn ObservationFn,
        states: &[f64],
        u_max: [f64; 2],
    ) -> Result<Vec<f64>, PolicyError> {
        self.skill_action_with_in(obs_fn, states, u_max, NetworkPrecision::F64)
    }

    /// As [`Skill::skill_action_with`] with the network evaluated in `precision`.
    pub fn skill_action_with_in(
        &self,
        obs_fn: &dyn ObservationFn,
        states: &[f64],
        u_max: [f64; 2],
        precision: NetworkPrecision,
    ) -> Result<Vec<f64>, PolicyError> {
        self.check_transform(obs_fn)?;
        check_input_bounds(u_max)?;
        if !states.len().is_multiple_of(3) {
            return Err(PolicyError::InputShape {
                argument: "states".into(),
                expected: "(M, 3)".into(),
                found: vec![states.len()],
            });
        }
        check_finite_input("states", states, 3)?;
        let (d, kernel) = (self.obs_dim(), active_kernel()?);
        Ok(
            self.run(kernel, states, 3, Some(u_max), precision, |x, obs| {
                for (s, o) in x.chunks_exact(3).zip(obs.chunks_exact_mut(d)) {
                    obs_fn.observe([s[0], s[1], s[2]], o);
                }
            }),
        )
    }

    fn check_transform(&self, obs_fn: &dyn ObservationFn) -> Result<(), PolicyError> {
        if obs_fn.id() != self.metadata.observation.id {
            return Err(PolicyError::BadArgument {
                argument: "observation transform".into(),
                value: obs_fn.id().to_string(),
                expected: format!("the skill's transform `{}`", self.metadata.observation.id),
            });
        }
        if obs_fn.dim() != self.obs_dim() {
            return Err(PolicyError::ObservationDim {
                transform: obs_fn.id().to_string(),
                field: "network input (layer_sizes[0])".into(),
                expected: obs_fn.dim(),
                found: self.obs_dim(),
            });
        }
        Ok(())
    }

    /// The pipeline over row blocks (parallel when there are several): `prep` fills the
    /// observation block from an input block of `width` columns. In `f32` the normalised
    /// observations are rounded to `f32` and the network's outputs widened (exactly) to `f64`.
    fn run<F>(
        &self,
        kernel: Kernel,
        inputs: &[f64],
        width: usize,
        u_max: Option<[f64; 2]>,
        precision: NetworkPrecision,
        prep: F,
    ) -> Vec<f64>
    where
        F: Fn(&[f64], &mut [f64]) + Sync,
    {
        let m = inputs.len() / width;
        let (d, o) = (self.obs_dim(), self.action_dim());
        let mut out = vec![0.0; m * o];
        let block = |x: &[f64], y: &mut [f64]| {
            let rows = x.len() / width;
            let mut obs = vec![0.0; rows * d];
            prep(x, &mut obs);
            if let Some(n) = &self.normalizer {
                obs.chunks_exact_mut(d).for_each(|r| n.apply(r));
            }
            match precision {
                NetworkPrecision::F64 => self.mlp.forward_into(kernel, &obs, y),
                NetworkPrecision::F32 => {
                    let obs32: Vec<f32> = obs.iter().map(|&v| v as f32).collect();
                    let mut y32 = vec![0.0f32; y.len()];
                    self.mlp.forward_into(kernel, &obs32, &mut y32);
                    for (a, b) in y.iter_mut().zip(&y32) {
                        *a = f64::from(*b);
                    }
                }
            }
            y.chunks_exact_mut(o).for_each(|r| self.action.apply(r));
            if let Some(u) = u_max {
                scale_to_inputs(y, u);
            }
        };
        if m <= BLOCK_ROWS {
            block(inputs, &mut out);
        } else {
            inputs
                .par_chunks(BLOCK_ROWS * width)
                .zip(out.par_chunks_mut(BLOCK_ROWS * o))
                .for_each(|(x, y)| block(x, y));
        }
        out
    }

    /// Physical inputs for `states` into `out` (one per state) through the built-in observation
    /// transform, on the calling thread, for a caller that already splits the work (the
    /// reachability engine's chunks): the states are read in place and their finiteness checked
    /// while they are observed (no copy, no separate pass), the scratch buffers are the
    /// thread's own and reused, and `u_max` must have been checked (as [`SkillLaw`]'s
    /// constructor does). The same bits as [`Skill::skill_action_in`].
    ///
    /// [`SkillLaw`]: super::feedback::SkillLaw
    pub(crate) fn inputs_into(
        &self,
        kernel: Kernel,
        states: &[[f64; 3]],
        u_max: [f64; 2],
        precision: NetworkPrecision,
        out: &mut [[f64; 2]],
    ) -> Result<(), PolicyError> {
        assert_eq!(states.len(), out.len(), "inputs_into: one input per state");
        assert_eq!(self.action_dim(), 2, "inputs_into: two inputs");
        let n = states.len();
        let finite = SCRATCH.with_borrow_mut(|obs| {
            let mut io = LawTiles {
                skill: self,
                states,
                out,
                u_max,
                obs,
                block: 0,
                block_len: 0,
                finite: true,
            };
            match precision {
                NetworkPrecision::F64 => self.mlp.forward_tiles::<f64, _>(kernel, n, &mut io),
                NetworkPrecision::F32 => self.mlp.forward_tiles::<f32, _>(kernel, n, &mut io),
            }
            io.finite
        });
        if !finite {
            return check_finite_input("states", states.as_flattened(), 3);
        }
        Ok(())
    }

    /// Lipschitz bound of `raw observation ↦ action` (normalisation, MLP, post-processing).
    pub fn lipschitz_observation_to_action(&self) -> NetworkBound {
        network_bound(&self.mlp, &self.in_scales(), &self.action.scales())
    }

    /// Lipschitz bound of `raw observation ↦ physical input` (`u = a ⊙ u_max`).
    pub fn lipschitz_observation_to_input(
        &self,
        u_max: [f64; 2],
    ) -> Result<NetworkBound, PolicyError> {
        check_input_bounds(u_max)?;
        Ok(network_bound(
            &self.mlp,
            &self.in_scales(),
            &self.out_scales(u_max),
        ))
    }

    fn out_scales(&self, u_max: [f64; 2]) -> Vec<f64> {
        self.action
            .scales()
            .iter()
            .zip(u_max)
            .map(|(a, u)| a * u)
            .collect()
    }

    /// Lipschitz bound of `state ↦ physical input` over states with positions in `domain`,
    /// through the built-in observation transform.
    pub fn lipschitz_state_to_input(
        &self,
        domain: &PositionBox,
        u_max: [f64; 2],
    ) -> Result<SkillLipschitz, PolicyError> {
        self.lipschitz_state_to_input_with(self.observation.as_ref(), domain, u_max)
    }

    /// As [`Skill::lipschitz_state_to_input`] with an external observation transform.
    pub fn lipschitz_state_to_input_with(
        &self,
        obs_fn: &dyn ObservationFn,
        domain: &PositionBox,
        u_max: [f64; 2],
    ) -> Result<SkillLipschitz, PolicyError> {
        self.check_transform(obs_fn)?;
        check_input_bounds(u_max)?;
        let network = network_bound(&self.mlp, &self.in_scales(), &self.out_scales(u_max));
        let observation = obs_fn.lipschitz_bound(domain);
        Ok(SkillLipschitz {
            observation,
            total: observation * network.product,
            network,
        })
    }

    fn in_scales(&self) -> Vec<f64> {
        match &self.normalizer {
            Some(n) => n.scales(),
            None => vec![1.0; self.obs_dim()],
        }
    }

    /// The skill as a safetensors file (weights as `F32`, rounding any value not representable).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut c = Container::default();
        c.metadata
            .insert(METADATA_KEY.into(), self.metadata.to_json().to_string());
        for (i, l) in self.mlp.layers().iter().enumerate() {
            c.tensors.insert(
                SkillMetadata::weight_name(i),
                RawTensor {
                    dtype: Dtype::F32,
                    shape: vec![l.out_dim(), l.in_dim()],
                    values: l.weight().to_vec(),
                },
            );
            c.tensors.insert(
                SkillMetadata::bias_name(i),
                RawTensor {
                    dtype: Dtype::F32,
                    shape: vec![l.out_dim()],
                    values: l.bias().to_vec(),
                },
            );
        }
        container::write(&c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::{load_skill, SimdPath};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The engine's fused per-tile pipeline ([`Skill::inputs_into`]) gives the same bits as the
    /// batch API ([`Skill::skill_action_in`]) on every SIMD path the CPU has, in both
    /// precisions, for tile remainders and several tiles; a non-finite state is a typed error.
    #[test]
    fn fused_pipeline_matches_the_batch_api_bit_for_bit() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../agents/skills/paper/l3.safetensors"
        );
        let skill = load_skill(path, None).unwrap();
        let u_max = [0.22, 0.15];
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for n in [1usize, 5, 15, 16, 17, 31, 32, 33, 97, 1030] {
            let states: Vec<[f64; 3]> = (0..n)
                .map(|_| {
                    [
                        rng.random_range(-1.0..5.0),
                        rng.random_range(-1.0..5.0),
                        rng.random_range(-7.0..7.0),
                    ]
                })
                .collect();
            for precision in [NetworkPrecision::F64, NetworkPrecision::F32] {
                let want = skill
                    .skill_action_in(states.as_flattened(), u_max, precision)
                    .unwrap();
                for simd in SimdPath::supported() {
                    let mut got = vec![[9.0; 2]; n];
                    skill
                        .inputs_into(
                            simd.supported_kernel().unwrap(),
                            &states,
                            u_max,
                            precision,
                            &mut got,
                        )
                        .unwrap();
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(
                        bits(got.as_flattened()),
                        bits(&want),
                        "{simd} {precision:?} n = {n}"
                    );
                }
            }
        }
        let mut bad = vec![[1.0, 1.0, 0.0]; 30];
        bad[27][2] = f64::NAN;
        let mut out = vec![[0.0; 2]; 30];
        let e = skill
            .inputs_into(
                active_kernel().unwrap(),
                &bad,
                u_max,
                NetworkPrecision::F32,
                &mut out,
            )
            .unwrap_err();
        assert!(e.to_string().contains("27"), "{e}");
    }
}
