//! Moore's partition refinement on a BDD-guarded automaton, then canonical numbering.
//!
//! Two states are merged iff they agree on acceptance and, for every class, reach it under the
//! same guard (guards are canonical BDDs, so "same" is an id comparison). The quotient is
//! numbered breadth-first from the initial state, visiting successors in order of the smallest
//! letter of their guard, so equal languages give identical automata.

use std::collections::{HashMap, VecDeque};
use std::sync::Arc;

use super::bdd::BddId;
use super::guard::Guard;
use super::translate::Raw;
use super::{Dfa, Edge};

/// The minimal automaton of `raw` restricted to its reachable part.
pub(crate) fn minimise(mut raw: Raw, props: Arc<[String]>) -> Dfa {
    // Reachable states, in discovery order.
    let n0 = raw.accepting.len();
    let mut reach = vec![false; n0];
    let mut order = vec![raw.initial];
    reach[raw.initial] = true;
    let mut i = 0;
    while i < order.len() {
        for &(d, _) in &raw.edges[order[i]] {
            if !reach[d] {
                reach[d] = true;
                order.push(d);
            }
        }
        i += 1;
    }
    // Moore refinement over the reachable states.
    let mut class: Vec<usize> = vec![usize::MAX; n0];
    for &s in &order {
        class[s] = usize::from(raw.accepting[s]);
    }
    let mut count = order
        .iter()
        .map(|&s| class[s])
        .collect::<std::collections::BTreeSet<_>>()
        .len();
    loop {
        let mut sigs: HashMap<(usize, Vec<(usize, BddId)>), usize> = HashMap::new();
        let mut next = vec![usize::MAX; n0];
        for &s in &order {
            let mut by_class: Vec<(usize, BddId)> = Vec::new();
            for &(d, g) in &raw.edges[s] {
                let c = class[d];
                match by_class.iter_mut().find(|(k, _)| *k == c) {
                    Some((_, acc)) => *acc = raw.bdd.or(*acc, g),
                    None => by_class.push((c, g)),
                }
            }
            by_class.sort_unstable();
            let fresh = sigs.len();
            next[s] = *sigs.entry((class[s], by_class)).or_insert(fresh);
        }
        let new_count = sigs.len();
        class = next;
        if new_count == count {
            break;
        }
        count = new_count;
    }
    // Quotient edges from one representative per class.
    let mut rep: HashMap<usize, usize> = HashMap::new();
    for &s in &order {
        rep.entry(class[s]).or_insert(s);
    }
    let quotient_edges = |raw: &mut Raw, c: usize| -> Vec<(usize, BddId)> {
        let s = rep[&c];
        let mut by_class: Vec<(usize, BddId)> = Vec::new();
        for (d, g) in raw.edges[s].clone() {
            let k = class[d];
            match by_class.iter_mut().find(|(x, _)| *x == k) {
                Some((_, acc)) => *acc = raw.bdd.or(*acc, g),
                None => by_class.push((k, g)),
            }
        }
        by_class.sort_by_key(|&(_, g)| raw.bdd.min_letter(g).unwrap_or(u64::MAX));
        by_class
    };
    // Breadth-first renumbering.
    let mut number: HashMap<usize, usize> = HashMap::new();
    let mut queue = VecDeque::new();
    let c0 = class[raw.initial];
    number.insert(c0, 0);
    queue.push_back(c0);
    let mut classes = Vec::new();
    let mut out_edges: Vec<Vec<(usize, BddId)>> = Vec::new();
    while let Some(c) = queue.pop_front() {
        classes.push(c);
        let es = quotient_edges(&mut raw, c);
        for &(k, _) in &es {
            if !number.contains_key(&k) {
                number.insert(k, number.len());
                queue.push_back(k);
            }
        }
        out_edges.push(es);
    }
    let accepting: Vec<bool> = classes.iter().map(|c| raw.accepting[rep[c]]).collect();
    let edges: Vec<Vec<Edge>> = out_edges
        .into_iter()
        .map(|es| {
            es.into_iter()
                .map(|(k, g)| Edge {
                    target: number[&k],
                    guard: Guard::new(props.clone(), raw.bdd.isop(g)),
                })
                .collect()
        })
        .collect();
    Dfa::assemble(props, 0, accepting, edges, false)
}
