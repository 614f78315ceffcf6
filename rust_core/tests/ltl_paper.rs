//! The paper's formulas (shared/paper.tex): Example 2 / Fig. 2a, Sec. V eq. LTL1, the hardware
//! task of Sec. V-C and Appendix B, with the automata the paper describes. The paper's state
//! names are matched by structure: q0 is the initial state, qF the accepting one, and the middle
//! states by the region that leads into them.

use std::collections::BTreeSet;
use std::time::Instant;

use skillweave_core::dfa::{Dfa, Guard};

const EXAMPLE2: &str = "(◇ l1) ∧ (◇ l2) ∧ (¬ l1 U l2) ∧ (¬ (l3 ∨ l4 ∨ l5) U l1)";
const SEC5: &str = "F l1 & F l3 & (!(l4 | l5) U l1) & (!(l4 | l5) U l3)";
const HARDWARE: &str = "F l1 & F l2 & (!l1 U l2) & (!(l4 | l5 | l6) U l1) & (!(l4 | l5 | l6) U l2)";
const APPENDIX_B: &str = "F l1 & F l2 & F l3 & (!l2 U l3) & (!l1 U l2) & (!l4 U l1) & (!l5 U l1)";

/// ∅ and the singletons: pairwise disjoint regions.
fn disjoint(regions: &[&str]) -> Vec<BTreeSet<String>> {
    let mut v = vec![BTreeSet::new()];
    v.extend(regions.iter().map(|r| [r.to_string()].into()));
    v
}

/// Whether `g` holds exactly on the labels where `want` does, over all 2^n labels.
fn same_function(d: &Dfa, g: &Guard, want: impl Fn(&dyn Fn(&str) -> bool) -> bool) -> bool {
    let n = d.props().len();
    (0..1u64 << n).all(|l| {
        let has = |p: &str| (l >> d.props().iter().position(|q| q == p).unwrap()) & 1 == 1;
        g.holds(l) == want(&has)
    })
}

/// The non-sink, non-self-loop transitions as (source, target).
fn moves(d: &Dfa) -> Vec<(usize, usize)> {
    d.transitions()
        .into_iter()
        .filter(|&(s, t, _)| s != t && Some(t) != d.sink() && Some(s) != d.sink())
        .map(|(s, t, _)| (s, t))
        .collect()
}

fn accepting(d: &Dfa) -> usize {
    let a = d.accepting_states();
    assert_eq!(a.len(), 1);
    a[0]
}

/// The target of q's edge whose guard contains the label `regions`.
fn via(d: &Dfa, q: usize, regions: &[&str]) -> usize {
    d.step(q, d.letter(regions.iter().copied()))
        .unwrap()
        .unwrap()
}

#[test]
fn example2_reach_avoid_sets() {
    let d = Dfa::parse(EXAMPLE2).unwrap();
    let q0 = d.initial();
    let qf = accepting(&d);
    let q1 = via(&d, q0, &["l2"]);
    assert!(q1 != q0 && q1 != qf);
    assert_eq!(d.num_states() - usize::from(d.sink().is_some()), 3);
    assert_eq!(
        d.successors(q0)
            .unwrap()
            .into_iter()
            .filter(|&q| Some(q) != d.sink())
            .collect::<Vec<_>>()
            .len(),
        3
    );
    // X_{q0→q0} = X \ (l1 ∪ ... ∪ l5)
    let g = d.guard(q0, q0).unwrap().unwrap();
    assert!(same_function(&d, g, |h| !(h("l1")
        || h("l2")
        || h("l3")
        || h("l4")
        || h("l5"))));
    // X_{q0→q1} = (X \ (l1 ∪ l3 ∪ l4 ∪ l5)) ∩ l2
    let g = d.guard(q0, q1).unwrap().unwrap();
    assert!(same_function(&d, g, |h| h("l2")
        && !(h("l1") || h("l3") || h("l4") || h("l5"))));
    // X_{q0→qF} = l2 ∩ l1
    let g = d.guard(q0, qf).unwrap().unwrap();
    assert!(same_function(&d, g, |h| h("l1") && h("l2")));
    assert_eq!(g.to_string(), "l1 & l2");
    // R_{q1} = {q1, qF}; X_{q1→q1} = X \ (l1 ∪ l3 ∪ l4 ∪ l5); X_{q1→qF} = l1
    let g = d.guard(q1, q1).unwrap().unwrap();
    assert!(same_function(&d, g, |h| !(h("l1")
        || h("l3")
        || h("l4")
        || h("l5"))));
    let g = d.guard(q1, qf).unwrap().unwrap();
    assert_eq!(g.to_string(), "l1");
    // Ξ sets of Example 3 on the edges: Ξ_{q0→q1} = {ξ2}, Ξ_{q1→qF} = {ξ1}.
    let ra = d.decompose();
    let find = |s, t| ra.iter().find(|e| e.source == s && e.target == t).unwrap();
    assert_eq!(find(q0, q1).candidates, ["l2".to_string()].into());
    assert_eq!(find(q1, qf).candidates, ["l1".to_string()].into());
    assert_eq!(
        find(q0, qf).candidates,
        ["l1".to_string(), "l2".to_string()].into()
    );
    assert!(ra.iter().all(|e| e.has_self_loop()));
}

#[test]
fn section5_four_states_five_moves_and_pruning() {
    let d = Dfa::parse(SEC5).unwrap();
    let q0 = d.initial();
    let qf = accepting(&d);
    assert_eq!(d.num_states() - usize::from(d.sink().is_some()), 4);
    let m = moves(&d);
    assert_eq!(m.len(), 5, "{m:?}");
    assert!(m.contains(&(q0, qf)));
    let p = d.prune(&disjoint(&["l1", "l2", "l3", "l4", "l5"]));
    let pm = moves(&p);
    assert_eq!(pm.len(), 4, "{pm:?}");
    let (p0, pf) = (p.initial(), accepting(&p));
    assert!(!pm.contains(&(p0, pf)), "q0→qF needs l1 and l3 at once");
    // The decomposition of the pruned DFA: q0→q1 (reach l1), q0→q2 (reach l3), then qF.
    let ra = p.decompose();
    assert_eq!(ra.len(), 4);
    let from0: BTreeSet<BTreeSet<String>> = ra
        .iter()
        .filter(|e| e.source == p0)
        .map(|e| e.candidates.clone())
        .collect();
    assert_eq!(
        from0,
        [["l1".to_string()].into(), ["l3".to_string()].into()].into()
    );
    // Unrolled D': two simple paths to qF, each with its own replica.
    let u = p.unroll(1000).unwrap();
    assert_eq!(u.nodes.iter().filter(|n| n.state == pf).count(), 2);
}

#[test]
fn hardware_task_is_a_chain_after_pruning() {
    let d = Dfa::parse(HARDWARE).unwrap();
    let q0 = d.initial();
    let qf = accepting(&d);
    let q1 = via(&d, q0, &["l2"]);
    assert_eq!(d.num_states() - usize::from(d.sink().is_some()), 3);
    assert_eq!(moves(&d).len(), 3);
    let p = d.prune(&disjoint(&["l1", "l2", "l4", "l5", "l6"]));
    assert_eq!(moves(&p), vec![(q0, q1), (q1, qf)]);
    let ra = p.decompose();
    assert_eq!(ra[0].candidates, ["l2".to_string()].into());
    assert_eq!(ra[1].candidates, ["l1".to_string()].into());
    let stay = ra[0].stay.as_ref().unwrap();
    assert!(same_function(&p, stay, |h| !(h("l1")
        || h("l2")
        || h("l4")
        || h("l5")
        || h("l6"))));
}

#[test]
fn appendix_b_pruned_edges() {
    let d = Dfa::parse(APPENDIX_B).unwrap();
    let q0 = d.initial();
    let qf = accepting(&d);
    let q1 = via(&d, q0, &["l3"]);
    let q2 = via(&d, q1, &["l2"]);
    assert_eq!(d.num_states() - usize::from(d.sink().is_some()), 4);
    assert_eq!(via(&d, q2, &["l1"]), qf);
    let before = moves(&d);
    for e in [(q0, q1), (q0, q2), (q0, qf), (q1, q2), (q1, qf), (q2, qf)] {
        assert!(before.contains(&e), "{e:?} missing from {before:?}");
    }
    assert_eq!(before.len(), 6);
    let p = d.prune(&disjoint(&["l1", "l2", "l3", "l4", "l5"]));
    // State numbers survive pruning here (all four stay reachable).
    assert_eq!(p.num_states(), d.num_states());
    let after = moves(&p);
    assert_eq!(
        after,
        vec![(q0, q1), (q1, q2), (q2, qf)],
        "q0→qF, q1→qF and q0→q2 pruned"
    );
    // Ξ_{q0→q1} = {ξ3}, Ξ_{q1→q2} = {ξ2}, and q0's stay set avoids l1, l2, l4, l5 (and l3).
    let ra = p.decompose();
    assert_eq!(ra[0].candidates, ["l3".to_string()].into());
    assert_eq!(ra[1].candidates, ["l2".to_string()].into());
    let stay = ra[0].stay.as_ref().unwrap();
    assert!(same_function(&p, stay, |h| !(h("l1")
        || h("l2")
        || h("l3")
        || h("l4")
        || h("l5"))));
}

#[test]
fn paper_formulas_translate_in_well_under_10ms() {
    for f in [EXAMPLE2, SEC5, HARDWARE, APPENDIX_B] {
        let best = (0..5)
            .map(|_| {
                let t = Instant::now();
                Dfa::parse(f).unwrap();
                t.elapsed()
            })
            .min()
            .unwrap();
        assert!(best.as_secs_f64() < 0.010, "{f}: {best:?}");
    }
}

#[test]
fn overlapping_regions_keep_simultaneous_edges() {
    // If l1 and l3 overlap, q0→qF (both at once) is realisable and stays.
    let d = Dfa::parse(SEC5).unwrap();
    let mut labels = disjoint(&["l1", "l2", "l3", "l4", "l5"]);
    labels.push(["l1".to_string(), "l3".to_string()].into());
    let p = d.prune(&labels);
    assert!(moves(&p).contains(&(p.initial(), accepting(&p))));
    assert_eq!(moves(&p).len(), 5);
    // An overlap of a target with an obstacle keeps the sink edges but no new moves.
    let mut labels = disjoint(&["l1", "l2", "l3", "l4", "l5"]);
    labels.push(["l1".to_string(), "l4".to_string()].into());
    assert_eq!(moves(&d.prune(&labels)).len(), 4);
}
