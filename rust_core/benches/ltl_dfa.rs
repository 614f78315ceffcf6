//! Translation time and automaton size: the paper's formulas and conjunctions of k reach tasks
//! (`F g1 & ... & F gk`) and k reach-avoid tasks (`(!o U g1) & ... & (!o U gk)`), k = 1..10.
//! Run with `cargo bench --bench ltl_dfa`; state counts are printed before each group.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use skillweave_core::dfa::Dfa;

const PAPER: &[(&str, &str)] = &[
    (
        "example2",
        "F l1 & F l2 & (!l1 U l2) & (!(l3 | l4 | l5) U l1)",
    ),
    (
        "sec5",
        "F l1 & F l3 & (!(l4 | l5) U l1) & (!(l4 | l5) U l3)",
    ),
    (
        "hardware",
        "F l1 & F l2 & (!l1 U l2) & (!(l4 | l5 | l6) U l1) & (!(l4 | l5 | l6) U l2)",
    ),
    (
        "appendix_b",
        "F l1 & F l2 & F l3 & (!l2 U l3) & (!l1 U l2) & (!l4 U l1) & (!l5 U l1)",
    ),
];

fn conj_f(k: usize) -> String {
    (1..=k)
        .map(|i| format!("F g{i}"))
        .collect::<Vec<_>>()
        .join(" & ")
}

fn conj_u(k: usize) -> String {
    (1..=k)
        .map(|i| format!("(!o U g{i})"))
        .collect::<Vec<_>>()
        .join(" & ")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("paper");
    for (name, f) in PAPER {
        let d = Dfa::parse(f).unwrap();
        println!(
            "paper/{name}: {} states, {} edges",
            d.num_states(),
            d.transitions().len()
        );
        g.bench_function(*name, |b| b.iter(|| Dfa::parse(f).unwrap()));
    }
    g.finish();
    for (group, make) in [
        ("conj_F", conj_f as fn(usize) -> String),
        ("conj_U", conj_u),
    ] {
        let mut g = c.benchmark_group(group);
        g.sample_size(10);
        for k in 1..=10 {
            let f = make(k);
            let d = Dfa::parse(&f).unwrap();
            println!(
                "{group}/{k}: {} states, {} edges",
                d.num_states(),
                d.transitions().len()
            );
            g.bench_with_input(BenchmarkId::from_parameter(k), &f, |b, f| {
                b.iter(|| Dfa::parse(f).unwrap())
            });
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
