//! The adversary's planning of validation noise (`compose::rollout_adversary::adversary_plans`)
//! on the hand-made corridor scenario (`rust_core/scenarios/corridor.toml`, the built-in `corridor`): its plans are those of the
//! sequential per-robot search (leg plans, then the whole strategy from them) whatever the thread
//! count, it reports robots planned per phase in increasing counts, and it stops when told to.

use skillweave_core::certificate::Certificate;
use skillweave_core::compose::rollout::PlanLeg;
use skillweave_core::compose::rollout_adversary::{
    adversary_plans, best_plan, distance, heading_excess, Law, PHASES,
};
use skillweave_core::compose::rollout_noise::corners;
use skillweave_core::compose::{ComposeSkill, SearchMode, Verifier, VerifyOptions};
use skillweave_core::dynamics::noise::seeded_rng;
use skillweave_core::dynamics::{step_projected, RobotParams, State};
use skillweave_core::limits::Interrupted;
use skillweave_core::reach::ReachSet;
use skillweave_core::scenario::Scenario;

/// The corridor, its go-to skills, the `a_then_b` certificate's rollout plan (small M) and
/// `n` initial states drawn in X0.
fn setup(n: usize) -> (Scenario, Vec<ComposeSkill>, Vec<PlanLeg>, Vec<State>) {
    let sc =
        Scenario::from_toml(include_str!("../scenarios/corridor.toml"), "corridor.toml").unwrap();
    let skills: Vec<ComposeSkill> = ["a", "b"]
        .iter()
        .map(|r| ComposeSkill::go_to(&sc, r).unwrap())
        .collect();
    let mut v = Verifier::new(sc.clone(), skills.clone()).unwrap();
    let mut o = VerifyOptions::default();
    o.reach.num_samples = 3000;
    o.reach.epsilon = 0.01;
    o.reach.horizon = 30;
    o.search.mode = SearchMode::Best;
    let spec = v.resolve("a_then_b", None).unwrap();
    let run = v.verify(&spec, &o, &mut |_, _| true).unwrap();
    let cert = Certificate::build(v.scenario(), v.skills(), &run);
    assert!(cert.verified);
    let plan = cert.rollout_plan(&skills).unwrap();
    let init = sc.initial_set("start").unwrap().clone();
    let x0 = (0..n as u64)
        .map(|i| init.sample_one(&mut seeded_rng(7, i)))
        .collect();
    (sc, skills, plan, x0)
}

/// The plans computed one robot after another, written out here from the module's documented
/// procedure (the leg plans from where the robot is at each leg's start, then the whole
/// strategy from their concatenation).
fn sequential(
    skills: &[ComposeSkill],
    plan: &[PlanLeg],
    robot: &RobotParams,
    x0: &[State],
    cs: &[State; 8],
) -> Vec<Vec<State>> {
    let mut laws: Vec<&Law> = vec![];
    let mut sets: Vec<Option<&ReachSet>> = vec![];
    let mut legs = vec![];
    for p in plan {
        let Some(s) = p.leg.skill else { continue };
        let a = laws.len();
        for h in 0..p.leg.horizon {
            laws.push(skills[s].law.as_ref());
            sets.push(p.sets.get(h));
        }
        legs.push((a, laws.len(), !p.sets.is_empty()));
    }
    let d3 = |h: usize, y: State| sets[h].map_or(f64::NEG_INFINITY, |s| distance(s, y));
    let dh = |h: usize, y: State| {
        sets[h].map_or(f64::NEG_INFINITY, |s| heading_excess(s.heading_range(), y))
    };
    let mut out = vec![];
    for x in x0 {
        let (mut warm, mut y, mut u) = (vec![], *x, [[0.0; 2]]);
        for &(a, b, has_sets) in &legs {
            let seg = if has_sets {
                let d3a = |h: usize, y: State| d3(a + h, y);
                let dha = |h: usize, y: State| dh(a + h, y);
                best_plan(&laws[a..b], robot, y, (&d3a, &dha), cs, None)
            } else {
                vec![[0.0; 3]; b - a]
            };
            for (h, v) in seg.iter().enumerate() {
                laws[a + h].inputs(&[y], &mut u);
                y = step_projected(y, u[0], *v, robot);
            }
            warm.extend(seg);
        }
        out.push(best_plan(&laws, robot, *x, (&d3, &dh), cs, Some(&warm)));
    }
    out
}

#[test]
fn the_plans_are_the_sequential_ones_on_any_thread_count_and_progress_counts_up() {
    let (sc, skills, plan, x0) = setup(80);
    let robot = *sc.robot();
    let cs = corners(robot.noise_bound);
    let want = sequential(&skills, &plan, &robot, &x0, &cs);
    let f: usize = plan.iter().map(|p| p.leg.horizon).sum();
    assert!(want.iter().all(|p| p.len() == f));
    // The adversary is not idle: some robot's plan is not one corner held throughout.
    assert!(want.iter().any(|p| p.iter().any(|v| *v != p[0])));
    for threads in [1, 2, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut seen: Vec<(String, usize, usize)> = vec![];
        let got = pool
            .install(|| {
                adversary_plans(&skills, &plan, &robot, &x0, &cs, &mut |what, p| {
                    seen.push((what.to_string(), p.step, p.horizon));
                    true
                })
            })
            .unwrap();
        assert!(got == want, "{threads} threads: the plans differ");
        // Per phase, in order: counts from 0 up to every robot, increasing, more than two
        // reports when the robots span several chunks.
        for what in PHASES {
            let counts: Vec<usize> = seen
                .iter()
                .filter(|(w, _, n)| w == what && *n == x0.len())
                .map(|s| s.1)
                .collect();
            assert_eq!(counts.first(), Some(&0), "{what}: {seen:?}");
            assert_eq!(counts.last(), Some(&x0.len()), "{what}");
            assert!(counts.windows(2).all(|w| w[0] < w[1]), "{what}: {counts:?}");
            if threads == 1 {
                assert!(counts.len() > 3, "{what}: {counts:?}");
            }
        }
        // The phases follow one another, and nothing else is reported.
        let order: Vec<Option<usize>> = seen
            .iter()
            .map(|s| PHASES.iter().position(|w| *w == s.0))
            .collect();
        assert!(order.iter().all(Option::is_some), "{seen:?}");
        assert!(order.windows(2).all(|w| w[0] <= w[1]), "{order:?}");
    }
}

#[test]
fn planning_stops_when_progress_says_no() {
    let (sc, skills, plan, x0) = setup(60);
    let robot = *sc.robot();
    let cs = corners(robot.noise_bound);
    let mut calls = 0;
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let r = one.install(|| {
        adversary_plans(&skills, &plan, &robot, &x0, &cs, &mut |_, p| {
            calls += 1;
            p.step == 0
        })
    });
    assert_eq!(r, Err(Interrupted));
    // It stopped at the second report of the first phase (after one chunk of robots).
    assert_eq!(calls, 2);
}
