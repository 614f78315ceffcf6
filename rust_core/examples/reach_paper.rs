//! Runs the Section V task's two transitions of the `paper` scenario with a stand-in go-to-point
//! law and prints the verdicts and timings (the Rust side of `scripts/bench_reach.py`).
//!
//! `cargo run --release --example reach_paper -- [segment|step|trajectory] [M] [eps]`
use skillweave_core::reach::{
    run, BoxSet, Dnf, GoToPoint, Mode, ReachParams, ReachSet, Start, System, Transition,
};
use skillweave_core::scenario::Scenario;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = Mode::parse(args.get(1).map(String::as_str).unwrap_or("segment")).unwrap();
    let m: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(600_000);
    let eps: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.03);
    let sc = Scenario::builtin("paper").unwrap();
    let layout = sc.layout();
    let idx = |n: &str| layout.region_index(n).unwrap();
    let (l1, l3, l4, l5) = (idx("l1"), idx("l3"), idx("l4"), idx("l5"));
    let nr = layout.regions().len();
    let init = sc.initial_set("sec5").unwrap();
    let start = Start::Set(ReachSet::Box(BoxSet::new(init.lower, init.upper).unwrap()));
    let goal = |n: &str| layout.region(n).unwrap().centroid();
    let legs = [
        (
            goal("l3"),
            vec![(vec![], vec![l1, l4, l5])],
            vec![(vec![l3], vec![l1, l4, l5])],
        ),
        (
            goal("l1"),
            vec![(vec![], vec![l4, l5])],
            vec![(vec![l1], vec![l4, l5])],
        ),
    ];
    let mut start = start;
    let mut total = 0.0;
    for (k, (g, stay, reach)) in legs.into_iter().enumerate() {
        let cone: f64 = std::env::var("CONE")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(0.0);
        let env = |k: &str, d: f64| {
            std::env::var(k)
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(d)
        };
        let law = GoToPoint {
            cone,
            k_lin: if k == 0 { 1.0 } else { env("K_LIN", 0.08) },
            c_lin: if k == 0 { 0.22 } else { env("C_LIN", 2.75) },
            ..GoToPoint::new(g, 7.5)
        };
        let stay = Dnf::new(stay, nr).unwrap();
        let reach = Dnf::new(reach, nr).unwrap();
        let params = ReachParams {
            num_samples: m,
            epsilon: eps,
            horizon: 60,
            mode,
            seed: k as u64,
            ..Default::default()
        };
        let sys = System {
            robot: sc.robot(),
            law: &law,
            layout,
        };
        let res = run(
            sys,
            &start,
            Transition {
                stay: Some(&stay),
                reach: &reach,
            },
            &params,
            &mut |_| true,
        )
        .unwrap();
        println!("leg {k}: {:?}", res.verdict);
        println!("  timings {:?}", res.timings);
        println!(
            "  probability {:?}",
            format!("{:?}", res.probability)
                .chars()
                .take(400)
                .collect::<String>()
        );
        let verts: Vec<usize> = res
            .steps
            .iter()
            .map(|r| match &r.set {
                ReachSet::Padded(p) => p.hull().vertices().len(),
                _ => 0,
            })
            .collect();
        println!("  hull vertices per step {verts:?}");
        total += res.timings.total;
        start = match (mode, res.particles) {
            (Mode::Trajectory, Some(p)) => Start::Particles(p),
            _ => Start::Set(res.final_set.unwrap()),
        };
    }
    println!("total {total:.3} s");
}
