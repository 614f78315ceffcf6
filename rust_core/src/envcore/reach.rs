//! [`ReachCore`]: N reach-a-goal episodes stepped together, with shaped reward, termination on
//! reaching (position in the goal shrunk by the radius) or collision (position in an avoided
//! region inflated by the radius, or outside the shrunk workspace), truncation at `max_steps`,
//! and same-step autoreset.

use rand_chacha::ChaCha8Rng;

use super::{action_to_input, noise_stream, start_stream, EnvError, RewardConfig};
use crate::dynamics::noise::seeded_rng;
use crate::dynamics::{step_projected, NoiseSource, RobotParams, State};
use crate::geometry::{Label, Region};
use crate::observation::{ObservationTransform, GOAL_RELATIVE_V1};
use crate::scenario::{InitialSet, Scenario};

/// Batches of at least this many episodes are stepped in parallel: an episode step (noise,
/// dynamics, goal and collision tests, observation, reward) costs about 80 ns, far more than a
/// bare dynamics step, so parallelism pays off earlier than [`crate::dynamics::PAR_THRESHOLD`].
pub const ENV_PAR_THRESHOLD: usize = 512;

/// The fewest episodes one rayon task steps: a batch is halved (`rayon::join`) into about two
/// tasks per thread but never below this (1,024 episodes on 2 threads: 4 tasks of 256, some
/// 20 µs each, against a few µs of scheduling per task; smaller pieces cost more than they
/// gain, and with fewer pieces a thread preempted by other load holds up the whole step).
pub const ENV_MIN_CHUNK: usize = 256;

/// Candidates drawn for one free start before falling back to the start found at construction.
const START_TRIES: usize = 100_000;

/// Construction options of a [`ReachCore`] (the Python keyword arguments).
#[derive(Debug, Clone, PartialEq)]
pub struct ReachOptions {
    /// Number of parallel episodes.
    pub num_envs: usize,
    /// Seed of every stream.
    pub seed: u64,
    /// Episode length limit (truncation).
    pub max_steps: u64,
    /// Regions to avoid (`None`: the obstacles).
    pub avoid: Option<Vec<String>>,
    /// The reward.
    pub reward: RewardConfig,
    /// Whether to apply process noise.
    pub noise: bool,
    /// Start from this initial set instead of the free workspace.
    pub init_set: Option<String>,
}

impl Default for ReachOptions {
    fn default() -> Self {
        Self {
            num_envs: 1,
            seed: 0,
            max_steps: 200,
            avoid: None,
            reward: RewardConfig::default(),
            noise: true,
            init_set: None,
        }
    }
}

/// What one environment produced in a step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepRow {
    /// The next observation (the new episode's first one after a reset).
    pub obs: [f64; ObservationTransform::DIM],
    /// The reward.
    pub reward: f64,
    /// Episode ended by reaching (when terminating on the goal) or collision.
    pub terminated: bool,
    /// Episode cut at `max_steps`.
    pub truncated: bool,
    /// The last observation of a finished episode (zeros otherwise).
    pub final_obs: [f64; ObservationTransform::DIM],
    /// The position is in the goal shrunk by the radius.
    pub reached: bool,
    /// The robot collided.
    pub collided: bool,
}

#[derive(Debug, Clone)]
struct Slot {
    state: State,
    elapsed: u64,
    dist: f64,
    inside: bool,
    noise: NoiseSource,
    starts: ChaCha8Rng,
}

/// The immutable part, shared by every slot.
#[derive(Debug, Clone)]
struct Config {
    scenario: Scenario,
    goal: Region,
    transform: ObservationTransform,
    params: RobotParams,
    avoid: Label,
    exclude: Label,
    reward: RewardConfig,
    max_steps: u64,
    noise: bool,
    init: Option<InitialSet>,
    fallback_start: State,
}

impl Config {
    fn goal_distance(&self, x: &State) -> f64 {
        let (dx, dy) = (x[0] - self.transform.goal_x, x[1] - self.transform.goal_y);
        (dx * dx + dy * dy).sqrt()
    }

    fn sample_start(&self, rng: &mut ChaCha8Rng) -> State {
        if let Some(init) = &self.init {
            return init.sample_one(rng);
        }
        let layout = self.scenario.layout();
        for _ in 0..START_TRIES {
            if let Some(x) =
                layout.try_sample_free(rng, self.avoid, self.exclude, self.params.radius)
            {
                return x;
            }
        }
        self.fallback_start
    }

    fn restart(&self, slot: &mut Slot, state: Option<State>) {
        let x = state.unwrap_or_else(|| self.sample_start(&mut slot.starts));
        slot.state = x;
        slot.elapsed = 0;
        slot.dist = self.goal_distance(&x);
        slot.inside = self.goal.contains([x[0], x[1]], -self.params.radius);
    }

    fn step_one(&self, slot: &mut Slot, action: [f64; 2]) -> StepRow {
        let p = &self.params;
        let nu = if self.noise {
            slot.noise.sample()
        } else {
            [0.0; 3]
        };
        let x = step_projected(slot.state, action_to_input(action, p), nu, p);
        slot.elapsed += 1;
        let pos = [x[0], x[1]];
        let reached = self.goal.contains(pos, -p.radius);
        let collided = self
            .scenario
            .layout()
            .in_collision(pos, self.avoid, p.radius);
        let d = self.goal_distance(&x);
        let reward = self
            .reward
            .reward(slot.dist, d, reached, slot.inside, collided);
        let terminated = collided || (reached && self.reward.terminate_on_goal);
        let truncated = !terminated && slot.elapsed >= self.max_steps;
        slot.state = x;
        slot.dist = d;
        slot.inside = reached;
        let last = self.transform.apply(x);
        let mut row = StepRow {
            obs: last,
            reward,
            terminated,
            truncated,
            final_obs: [0.0; ObservationTransform::DIM],
            reached,
            collided,
        };
        if terminated || truncated {
            row.final_obs = last;
            self.restart(slot, None);
            row.obs = self.transform.apply(slot.state);
        }
        row
    }
}

/// N reach-a-goal episodes (see the module docs).
#[derive(Debug, Clone)]
pub struct ReachCore {
    config: Config,
    slots: Vec<Slot>,
}

/// Estimated bytes per environment (its slot, observation row, buffers of a step).
pub const ENV_BYTES: u128 = 1024;

impl ReachCore {
    /// Episodes toward the region `goal` of `scenario`. Fails on an unknown goal, avoid region or
    /// initial set, zero environments or steps, or when no free start state exists.
    pub fn new(scenario: &Scenario, goal: &str, opts: &ReachOptions) -> Result<Self, EnvError> {
        if opts.num_envs == 0 {
            return Err(EnvError::Config {
                field: "num_envs",
                value: "0".into(),
                reason: "must be at least 1",
            });
        }
        crate::limits::check_memory("num_envs", opts.num_envs as u128, ENV_BYTES, 0)?;
        if opts.max_steps == 0 {
            return Err(EnvError::Config {
                field: "max_steps",
                value: "0".into(),
                reason: "must be at least 1",
            });
        }
        opts.reward.validate()?;
        let transform = ObservationTransform::new(scenario, goal, GOAL_RELATIVE_V1)?;
        let goal_region = scenario.region(goal).map_err(Box::new)?.clone();
        let avoid = match &opts.avoid {
            None => scenario.obstacle_mask(),
            Some(names) => scenario.mask_of(names).map_err(Box::new)?,
        };
        let exclude = scenario.mask_of(&[goal]).map_err(Box::new)?;
        let init = match &opts.init_set {
            None => None,
            Some(name) => Some(scenario.initial_set(name).map_err(Box::new)?.clone()),
        };
        let params = *scenario.robot();
        let fallback_start = match &init {
            Some(s) => s.lower,
            None => scenario.layout().sample_free(
                &mut seeded_rng(opts.seed, u64::MAX),
                1,
                avoid,
                exclude,
                params.radius,
            )?[0],
        };
        let config = Config {
            scenario: scenario.clone(),
            goal: goal_region,
            transform,
            params,
            avoid,
            exclude,
            reward: opts.reward,
            max_steps: opts.max_steps,
            noise: opts.noise,
            init,
            fallback_start,
        };
        let slots = (0..opts.num_envs)
            .map(|i| Slot {
                state: fallback_start,
                elapsed: 0,
                dist: 0.0,
                inside: false,
                noise: NoiseSource::new(opts.seed, noise_stream(i), params.noise_bound),
                starts: seeded_rng(opts.seed, start_stream(i)),
            })
            .collect();
        let mut core = Self { config, slots };
        core.reset(None)?;
        Ok(core)
    }

    /// Number of episodes.
    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// Observation dimension.
    pub fn obs_dim(&self) -> usize {
        self.config.transform.dim()
    }

    /// The observation transform.
    pub fn transform(&self) -> &ObservationTransform {
        &self.config.transform
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.config.scenario
    }

    /// The avoided regions.
    pub fn avoid_mask(&self) -> Label {
        self.config.avoid
    }

    /// Current states.
    pub fn states(&self) -> Vec<State> {
        self.slots.iter().map(|s| s.state).collect()
    }

    /// Steps taken in each current episode.
    pub fn elapsed(&self) -> Vec<u64> {
        self.slots.iter().map(|s| s.elapsed).collect()
    }

    /// Restarts every noise and start stream from `seed`.
    pub fn seed(&mut self, seed: u64) {
        for (i, s) in self.slots.iter_mut().enumerate() {
            s.noise.reseed(seed, noise_stream(i));
            s.starts = seeded_rng(seed, start_stream(i));
        }
    }

    /// Resets every episode (to `states` when given, one per episode); returns the observations,
    /// row-major `num_envs × obs_dim`.
    pub fn reset(&mut self, states: Option<&[State]>) -> Result<Vec<f64>, EnvError> {
        if let Some(xs) = states {
            check_rows("states", self.slots.len(), xs.len())?;
        }
        let mut out = Vec::with_capacity(self.slots.len() * self.obs_dim());
        for (i, slot) in self.slots.iter_mut().enumerate() {
            self.config.restart(slot, states.map(|xs| xs[i]));
            out.extend_from_slice(&self.config.transform.apply(slot.state));
        }
        Ok(out)
    }

    /// Resets episode `index` (to `state` when given); returns its observation.
    pub fn reset_one(
        &mut self,
        index: usize,
        state: Option<State>,
    ) -> Result<[f64; ObservationTransform::DIM], EnvError> {
        let n = self.slots.len();
        let slot = self
            .slots
            .get_mut(index)
            .ok_or(EnvError::Index { index, num_envs: n })?;
        self.config.restart(slot, state);
        Ok(self.config.transform.apply(slot.state))
    }

    /// Steps every episode with its action (see the module docs); finished episodes restart in
    /// the same call. Parallel from [`ENV_PAR_THRESHOLD`] episodes.
    pub fn step(&mut self, actions: &[[f64; 2]]) -> Result<Vec<StepRow>, EnvError> {
        let mut rows = vec![StepRow::default(); self.slots.len()];
        self.step_into(actions, &mut rows)?;
        Ok(rows)
    }

    /// [`ReachCore::step`] into a caller-provided buffer (no allocation).
    pub fn step_into(
        &mut self,
        actions: &[[f64; 2]],
        rows: &mut [StepRow],
    ) -> Result<(), EnvError> {
        self.step_sink(actions, rows)
    }

    /// [`ReachCore::step`] into caller-provided column buffers ([`StepColumns`], e.g. the numpy
    /// arrays the Python binding returns): no allocation, no intermediate rows.
    pub fn step_columns(
        &mut self,
        actions: &[[f64; 2]],
        out: StepColumns<'_>,
    ) -> Result<(), EnvError> {
        self.step_sink(actions, out)
    }

    fn step_sink<S: RowSink>(&mut self, actions: &[[f64; 2]], out: S) -> Result<(), EnvError> {
        let n = self.slots.len();
        check_rows("actions", n, actions.len())?;
        out.check(n)?;
        let chunk = if n >= ENV_PAR_THRESHOLD {
            n.div_ceil(2 * rayon::current_num_threads())
                .max(ENV_MIN_CHUNK)
        } else {
            n
        };
        step_range(&self.config, &mut self.slots, actions, out, chunk);
        Ok(())
    }
}

fn check_rows(what: &'static str, expected: usize, got: usize) -> Result<(), EnvError> {
    if got == expected {
        Ok(())
    } else {
        Err(EnvError::Rows {
            what,
            expected,
            got,
        })
    }
}

/// Steps `slots` (with their `actions`) into `out`: serially up to `chunk` episodes, else split in
/// halves stepped with `rayon::join` (each episode's result depends on its own slot only, so the
/// split never changes a result).
fn step_range<S: RowSink>(
    config: &Config,
    slots: &mut [Slot],
    actions: &[[f64; 2]],
    mut out: S,
    chunk: usize,
) {
    if slots.len() <= chunk {
        for (i, (slot, a)) in slots.iter_mut().zip(actions).enumerate() {
            out.put(i, config.step_one(slot, *a));
        }
        return;
    }
    let mid = slots.len() / 2;
    let (s0, s1) = slots.split_at_mut(mid);
    let (a0, a1) = actions.split_at(mid);
    let (o0, o1) = out.split_at(mid);
    rayon::join(
        || step_range(config, s0, a0, o0, chunk),
        || step_range(config, s1, a1, o1, chunk),
    );
}

/// Where a step's per-episode results go: rows ([`StepRow`]) or columns ([`StepColumns`]).
trait RowSink: Send + Sized {
    /// Fails unless the sink holds exactly `n` episodes.
    fn check(&self, n: usize) -> Result<(), EnvError>;
    /// The first `mid` episodes and the rest.
    fn split_at(self, mid: usize) -> (Self, Self);
    /// Stores episode `i`'s result.
    fn put(&mut self, i: usize, row: StepRow);
}

impl RowSink for &mut [StepRow] {
    fn check(&self, n: usize) -> Result<(), EnvError> {
        check_rows("rows", n, self.len())
    }

    fn split_at(self, mid: usize) -> (Self, Self) {
        self.split_at_mut(mid)
    }

    #[inline]
    fn put(&mut self, i: usize, row: StepRow) {
        self[i] = row;
    }
}

/// Column buffers for [`ReachCore::step_columns`]: entry `i` of each (observation row `i`, the
/// `DIM` values from `i · DIM`, of `obs` and `final_obs`) is environment `i`'s [`StepRow`] field
/// of the same name.
#[derive(Debug)]
pub struct StepColumns<'a> {
    /// Next observations, row-major `N × DIM`.
    pub obs: &'a mut [f64],
    /// Rewards.
    pub reward: &'a mut [f64],
    /// Terminated flags.
    pub terminated: &'a mut [bool],
    /// Truncated flags.
    pub truncated: &'a mut [bool],
    /// Last observations of the finished episodes (zeros elsewhere), row-major `N × DIM`.
    pub final_obs: &'a mut [f64],
    /// Reached flags.
    pub reached: &'a mut [bool],
    /// Collided flags.
    pub collided: &'a mut [bool],
}

impl RowSink for StepColumns<'_> {
    fn check(&self, n: usize) -> Result<(), EnvError> {
        const D: usize = ObservationTransform::DIM;
        check_rows("obs", n * D, self.obs.len())?;
        check_rows("reward", n, self.reward.len())?;
        check_rows("terminated", n, self.terminated.len())?;
        check_rows("truncated", n, self.truncated.len())?;
        check_rows("final_obs", n * D, self.final_obs.len())?;
        check_rows("reached", n, self.reached.len())?;
        check_rows("collided", n, self.collided.len())
    }

    fn split_at(self, mid: usize) -> (Self, Self) {
        const D: usize = ObservationTransform::DIM;
        let (obs0, obs1) = self.obs.split_at_mut(mid * D);
        let (rew0, rew1) = self.reward.split_at_mut(mid);
        let (term0, term1) = self.terminated.split_at_mut(mid);
        let (trunc0, trunc1) = self.truncated.split_at_mut(mid);
        let (fin0, fin1) = self.final_obs.split_at_mut(mid * D);
        let (reach0, reach1) = self.reached.split_at_mut(mid);
        let (coll0, coll1) = self.collided.split_at_mut(mid);
        (
            Self {
                obs: obs0,
                reward: rew0,
                terminated: term0,
                truncated: trunc0,
                final_obs: fin0,
                reached: reach0,
                collided: coll0,
            },
            Self {
                obs: obs1,
                reward: rew1,
                terminated: term1,
                truncated: trunc1,
                final_obs: fin1,
                reached: reach1,
                collided: coll1,
            },
        )
    }

    #[inline]
    fn put(&mut self, i: usize, row: StepRow) {
        const D: usize = ObservationTransform::DIM;
        self.obs[i * D..(i + 1) * D].copy_from_slice(&row.obs);
        self.reward[i] = row.reward;
        self.terminated[i] = row.terminated;
        self.truncated[i] = row.truncated;
        self.final_obs[i * D..(i + 1) * D].copy_from_slice(&row.final_obs);
        self.reached[i] = row.reached;
        self.collided[i] = row.collided;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::LabelRule;

    fn paper() -> Scenario {
        Scenario::builtin("paper").unwrap()
    }

    #[test]
    fn free_starts_avoid_obstacles_and_the_goal() {
        let s = paper();
        let opts = ReachOptions {
            num_envs: 2000,
            seed: 4,
            ..Default::default()
        };
        let core = ReachCore::new(&s, "l3", &opts).unwrap();
        let goal = s.mask_of(&["l3"]).unwrap();
        for x in core.states() {
            assert!(!s.in_collision([x[0], x[1]], s.obstacle_mask()));
            assert_eq!(s.label([x[0], x[1]], LabelRule::Reach) & goal, 0);
        }
    }

    #[test]
    fn straight_into_the_goal_terminates_with_the_bonus_and_autoresets() {
        let s = paper();
        let opts = ReachOptions {
            num_envs: 1,
            noise: false,
            ..Default::default()
        };
        let mut core = ReachCore::new(&s, "l3", &opts).unwrap();
        // Facing +y just below l3 (shrunk: y >= 1.5): one full-speed step reaches y = 1.52.
        core.reset(Some(&[[2.6, 1.3, std::f64::consts::FRAC_PI_2]]))
            .unwrap();
        let row = core.step(&[[1.0, 0.0]]).unwrap()[0];
        assert!(row.reached && row.terminated && !row.truncated && !row.collided);
        let expected = 10.0 * (0.5 - 0.28) + 10.0 - 0.01;
        assert!((row.reward - expected).abs() < 1e-12, "{}", row.reward);
        let t = core.transform().clone();
        let last = t.apply([2.6, 1.52, std::f64::consts::FRAC_PI_2]);
        for (got, want) in row.final_obs.iter().zip(last) {
            assert!((got - want).abs() < 1e-12);
        }
        // Autoreset: a new free start, elapsed back to 0, obs is its observation.
        assert_eq!(core.elapsed(), vec![0]);
        assert_eq!(row.obs, t.apply(core.states()[0]));
    }

    #[test]
    fn collision_and_truncation() {
        let s = paper();
        let opts = ReachOptions {
            num_envs: 2,
            noise: false,
            max_steps: 3,
            ..Default::default()
        };
        let mut core = ReachCore::new(&s, "l1", &opts).unwrap();
        // Env 0 drives into the wall at x = 0 (heading -x from x = 0.25); env 1 stands still.
        core.reset(Some(&[[0.25, 2.0, std::f64::consts::PI], [4.0, 4.0, 0.0]]))
            .unwrap();
        let rows = core.step(&[[1.0, 0.0], [0.0, 0.0]]).unwrap();
        assert!(rows[0].collided && rows[0].terminated);
        let (d_prev, d) = ((0.35f64).hypot(2.1), (0.57f64).hypot(2.1));
        assert!((rows[0].reward - (10.0 * (d_prev - d) - 0.01 - 10.0)).abs() < 1e-9);
        assert!(!rows[1].terminated && !rows[1].truncated);
        core.step(&[[0.0, 0.0], [0.0, 0.0]]).unwrap();
        let rows = core.step(&[[0.0, 0.0], [0.0, 0.0]]).unwrap();
        assert!(rows[1].truncated && !rows[1].terminated);
        assert_eq!(rows[1].final_obs, core.transform().apply([4.0, 4.0, 0.0]));
        assert!(core.step(&[[0.0, 0.0]]).is_err());
    }

    #[test]
    fn seeding_reproduces_runs_serial_and_parallel() {
        let s = paper();
        for n in [3, ENV_PAR_THRESHOLD + 1] {
            let opts = ReachOptions {
                num_envs: n,
                seed: 9,
                max_steps: 5,
                ..Default::default()
            };
            let actions: Vec<[f64; 2]> =
                (0..n).map(|i| [0.8, (i % 5) as f64 * 0.3 - 0.6]).collect();
            let run = |seed: u64| {
                let mut c = ReachCore::new(&s, "l2", &opts).unwrap();
                c.seed(seed);
                let first = c.reset(None).unwrap();
                let mut out = first.clone();
                for _ in 0..12 {
                    for r in c.step(&actions).unwrap() {
                        out.extend_from_slice(&r.obs);
                        out.push(r.reward);
                    }
                }
                out
            };
            let (a, b, c) = (run(1), run(1), run(2));
            assert_eq!(a, b);
            assert_ne!(a, c);
        }
    }

    #[test]
    fn columns_equal_rows_serial_and_parallel() {
        let s = paper();
        for n in [5, ENV_PAR_THRESHOLD, 3 * ENV_MIN_CHUNK + 7] {
            let opts = ReachOptions {
                num_envs: n,
                seed: 3,
                max_steps: 4,
                ..Default::default()
            };
            let actions: Vec<[f64; 2]> = (0..n)
                .map(|i| [1.0 - (i % 3) as f64 * 0.5, (i % 7) as f64 * 0.3 - 0.9])
                .collect();
            let mut by_rows = ReachCore::new(&s, "l3", &opts).unwrap();
            let mut by_cols = by_rows.clone();
            const D: usize = ObservationTransform::DIM;
            let mut obs = vec![0.0; n * D];
            let mut fin = vec![0.0; n * D];
            let mut reward = vec![0.0; n];
            let mut finished = 0;
            for _ in 0..9 {
                let rows = by_rows.step(&actions).unwrap();
                let (mut term, mut trunc) = (vec![false; n], vec![false; n]);
                let (mut reach, mut coll) = (vec![false; n], vec![false; n]);
                let cols = StepColumns {
                    obs: &mut obs,
                    reward: &mut reward,
                    terminated: &mut term,
                    truncated: &mut trunc,
                    final_obs: &mut fin,
                    reached: &mut reach,
                    collided: &mut coll,
                };
                by_cols.step_columns(&actions, cols).unwrap();
                for (i, r) in rows.iter().enumerate() {
                    assert_eq!(r.obs, obs[i * D..(i + 1) * D]);
                    assert_eq!(r.final_obs, fin[i * D..(i + 1) * D]);
                    assert_eq!(r.reward, reward[i]);
                    assert_eq!(
                        [r.terminated, r.truncated, r.reached, r.collided],
                        [term[i], trunc[i], reach[i], coll[i]]
                    );
                    finished += usize::from(r.terminated || r.truncated);
                }
            }
            assert!(
                finished > 0,
                "the episodes must end (and restart) within the test"
            );
            assert_eq!(by_rows.states(), by_cols.states());
            // A column of the wrong length is named.
            let mut short = vec![0.0; n - 1];
            let (mut a, mut b, mut c, mut d) = (
                vec![false; n],
                vec![false; n],
                vec![false; n],
                vec![false; n],
            );
            let err = by_cols
                .step_columns(
                    &actions,
                    StepColumns {
                        obs: &mut obs,
                        reward: &mut short,
                        terminated: &mut a,
                        truncated: &mut b,
                        final_obs: &mut fin,
                        reached: &mut c,
                        collided: &mut d,
                    },
                )
                .unwrap_err();
            assert!(
                matches!(err, EnvError::Rows { what: "reward", .. }),
                "{err}"
            );
        }
    }

    #[test]
    fn init_set_starts_and_bad_options() {
        let s = paper();
        let opts = ReachOptions {
            num_envs: 500,
            init_set: Some("sec5".into()),
            ..Default::default()
        };
        let core = ReachCore::new(&s, "l3", &opts).unwrap();
        let set = s.initial_set("sec5").unwrap();
        assert!(core.states().iter().all(|x| set.contains(*x)));
        let bad = |o: ReachOptions, goal: &str| ReachCore::new(&s, goal, &o).is_err();
        assert!(bad(ReachOptions::default(), "nowhere"));
        assert!(bad(
            ReachOptions {
                num_envs: 0,
                ..Default::default()
            },
            "l1"
        ));
        assert!(bad(
            ReachOptions {
                avoid: Some(vec!["zz".into()]),
                ..Default::default()
            },
            "l1"
        ));
        assert!(bad(
            ReachOptions {
                init_set: Some("zz".into()),
                ..Default::default()
            },
            "l1"
        ));
    }
}
