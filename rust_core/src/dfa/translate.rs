//! Formula progression: from a [`CoSafe`] formula to a deterministic automaton over 2^AP whose
//! states are the residual obligations, then the good-prefix closure.
//!
//! A state is a positive Boolean combination of *atoms* (NNF nodes that read the input: literals,
//! `X`, `F`, `U`, `M`), kept as the antichain of its minimal clauses (a canonical form of a
//! monotone function), with clauses holding complementary literals dropped. Progressing through a
//! letter σ follows the expansion laws `F a = a ∨ X F a`, `a U b = b ∨ (a ∧ X(a U b))`,
//! `a M b = b ∧ (a ∨ X(a M b))`. The state `true` accepts, `false` is the rejecting sink. Each
//! state only branches on the propositions its atoms read now, so a state waiting on two regions
//! has four letter classes, not 2^|AP|.
//!
//! A finite word reaching `true` is an informative prefix; the good prefixes are the words after
//! which *every* infinite continuation reaches `true`. [`close_good_prefixes`] marks exactly those
//! states: s is good iff no path from s through non-accepting states ever closes a cycle (the
//! least fixpoint of "every successor is good"); on a finite graph this is "every infinite path
//! from s hits acceptance" by König's lemma.

use std::collections::HashMap;

use super::bdd::{Bdd, BddId, TRUE};
use super::DfaError;
use crate::limits::{check_interrupt, max_dfa_work, work::dfa_work_error};
use crate::ltl::{CoSafe, Nnf, NnfArena, NodeId};

/// Largest number of automaton states built before giving up.
pub const MAX_STATES: usize = 200_000;
/// Largest number of propositions one state may read in a single step (2^this letters).
pub const MAX_READ: u32 = 20;

type Clause = Vec<NodeId>;
type Pdnf = Vec<Clause>;

/// An automaton under construction: guards are BDDs in `bdd`, each state's out-edges have
/// distinct targets and guards partitioning the alphabet.
pub(crate) struct Raw {
    pub bdd: Bdd,
    pub initial: usize,
    pub accepting: Vec<bool>,
    pub edges: Vec<Vec<(usize, BddId)>>,
}

struct Progress<'a> {
    arena: &'a NnfArena,
    reads: Vec<u64>,
    cache: HashMap<(NodeId, u64), Pdnf>,
}

fn is_true(p: &Pdnf) -> bool {
    p.len() == 1 && p[0].is_empty()
}

fn is_subset(a: &[NodeId], b: &[NodeId]) -> bool {
    let mut j = 0;
    for x in a {
        while j < b.len() && b[j] < *x {
            j += 1;
        }
        if j == b.len() || b[j] != *x {
            return false;
        }
        j += 1;
    }
    true
}

fn merge(a: &[NodeId], b: &[NodeId]) -> Clause {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        if j == b.len() || (i < a.len() && a[i] < b[j]) {
            out.push(a[i]);
            i += 1;
        } else if i == a.len() || b[j] < a[i] {
            out.push(b[j]);
            j += 1;
        } else {
            out.push(a[i]);
            i += 1;
            j += 1;
        }
    }
    out
}

impl Progress<'_> {
    fn clash(&self, c: &Clause) -> bool {
        let (mut pos, mut neg) = (0u64, 0u64);
        for &a in c {
            if let Nnf::Lit { prop, positive } = self.arena.node(a) {
                if positive {
                    pos |= 1 << prop;
                } else {
                    neg |= 1 << prop;
                }
            }
        }
        pos & neg != 0
    }

    fn normalise(&self, mut p: Pdnf) -> Pdnf {
        p.retain(|c| !self.clash(c));
        p.sort_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.cmp(b)));
        p.dedup();
        let mut kept: Pdnf = Vec::with_capacity(p.len());
        for c in p {
            if !kept.iter().any(|k| is_subset(k, &c)) {
                kept.push(c);
            }
        }
        kept.sort();
        kept
    }

    fn or(&self, mut a: Pdnf, b: Pdnf) -> Pdnf {
        if is_true(&a) || is_true(&b) {
            return vec![vec![]];
        }
        a.extend(b);
        self.normalise(a)
    }

    fn and(&self, a: &Pdnf, b: &Pdnf) -> Pdnf {
        if a.is_empty() || b.is_empty() {
            return Vec::new();
        }
        let mut out = Vec::with_capacity(a.len() * b.len());
        for x in a {
            for y in b {
                out.push(merge(x, y));
            }
        }
        self.normalise(out)
    }

    /// The state for "node must hold from now on".
    fn dec(&self, id: NodeId) -> Pdnf {
        match self.arena.node(id) {
            Nnf::True => vec![vec![]],
            Nnf::False => Vec::new(),
            Nnf::And(a, b) => self.and(&self.dec(a), &self.dec(b)),
            Nnf::Or(a, b) => self.or(self.dec(a), self.dec(b)),
            _ => vec![vec![id]],
        }
    }

    /// What remains of "node holds now" after reading `letter`.
    fn prog(&mut self, id: NodeId, letter: u64) -> Pdnf {
        let key = (id, letter & self.reads[id as usize]);
        if let Some(p) = self.cache.get(&key) {
            return p.clone();
        }
        let atom = || vec![vec![id]];
        let r = match self.arena.node(id) {
            Nnf::True => vec![vec![]],
            Nnf::False => Vec::new(),
            Nnf::Lit { prop, positive } => {
                if ((letter >> prop) & 1 == 1) == positive {
                    vec![vec![]]
                } else {
                    Vec::new()
                }
            }
            Nnf::And(a, b) => {
                let (x, y) = (self.prog(a, letter), self.prog(b, letter));
                self.and(&x, &y)
            }
            Nnf::Or(a, b) => {
                let (x, y) = (self.prog(a, letter), self.prog(b, letter));
                self.or(x, y)
            }
            Nnf::Next(a) => self.dec(a),
            Nnf::Finally(a) => {
                let x = self.prog(a, letter);
                self.or(x, atom())
            }
            Nnf::Until(a, b) => {
                let (x, y) = (self.prog(a, letter), self.prog(b, letter));
                let stay = self.and(&x, &atom());
                self.or(y, stay)
            }
            Nnf::StrongRelease(a, b) => {
                let (x, y) = (self.prog(a, letter), self.prog(b, letter));
                let wait = self.or(x, atom());
                self.and(&y, &wait)
            }
            Nnf::Globally(_) | Nnf::Release(..) | Nnf::WeakUntil(..) => {
                unreachable!("CoSafe excludes safety operators")
            }
        };
        self.cache.insert(key, r.clone());
        r
    }

    fn successor(&mut self, state: &Pdnf, letter: u64) -> Pdnf {
        let mut out: Pdnf = Vec::new();
        for clause in state {
            let mut acc: Pdnf = vec![vec![]];
            for &a in clause {
                let p = self.prog(a, letter);
                acc = self.and(&acc, &p);
                if acc.is_empty() {
                    break;
                }
            }
            out = self.or(out, acc);
            if is_true(&out) {
                break;
            }
        }
        out
    }
}

/// Builds the progression automaton of `f` (accepting: the informative prefixes).
pub(crate) fn progression(f: &CoSafe) -> Result<Raw, DfaError> {
    let arena = f.arena();
    let mut reads = vec![0u64; arena.len()];
    for id in 0..arena.len() {
        reads[id] = match arena.node(id as NodeId) {
            Nnf::True | Nnf::False | Nnf::Next(_) => 0,
            Nnf::Lit { prop, .. } => 1 << prop,
            Nnf::Finally(a) | Nnf::Globally(a) => reads[a as usize],
            Nnf::And(a, b)
            | Nnf::Or(a, b)
            | Nnf::Until(a, b)
            | Nnf::Release(a, b)
            | Nnf::WeakUntil(a, b)
            | Nnf::StrongRelease(a, b) => reads[a as usize] | reads[b as usize],
        };
    }
    let mut pr = Progress {
        arena,
        reads,
        cache: HashMap::new(),
    };
    let mut bdd = Bdd::new();
    let mut index: HashMap<Pdnf, usize> = HashMap::new();
    let mut states: Vec<Pdnf> = Vec::new();
    let init = pr.dec(f.root());
    index.insert(init.clone(), 0);
    states.push(init);
    let mut edges: Vec<Vec<(usize, BddId)>> = Vec::new();
    // The work budget counts each state's letters when the state is discovered (before they are
    // enumerated), so a formula whose automaton blows up is refused while the first states are
    // being expanded.
    let budget = max_dfa_work() as u128;
    let mut work: u128 = 0;
    let mut masks: Vec<u64> = Vec::new();
    let reads_of = pr.reads.clone();
    let admit = |state: &Pdnf, count: usize, work: &mut u128| -> Result<u64, DfaError> {
        let mask = state
            .iter()
            .flatten()
            .fold(0u64, |m, &a| m | reads_of[a as usize]);
        if mask.count_ones() > MAX_READ {
            return Err(DfaError::TooManyPropositions {
                count: mask.count_ones() as usize,
                limit: MAX_READ as usize,
                what: "read by one automaton state in a single step",
            });
        }
        *work += 1u128 << mask.count_ones();
        if *work > budget {
            return Err(dfa_work_error(*work, count).into());
        }
        Ok(mask)
    };
    masks.push(admit(&states[0], 1, &mut work)?);
    let mut s = 0;
    while s < states.len() {
        let state = states[s].clone();
        let mask = masks[s];
        check_interrupt()?;
        let mut out: Vec<(usize, BddId)> = Vec::new();
        let mut sub = 0u64;
        let mut polled = 0u32;
        loop {
            polled = polled.wrapping_add(1);
            if polled.is_multiple_of(256) {
                check_interrupt()?;
            }
            let succ = pr.successor(&state, sub);
            let d = match index.get(&succ) {
                Some(&d) => d,
                None => {
                    if states.len() >= MAX_STATES {
                        return Err(DfaError::TooManyStates { limit: MAX_STATES });
                    }
                    let d = states.len();
                    masks.push(admit(&succ, d + 1, &mut work)?);
                    index.insert(succ.clone(), d);
                    states.push(succ);
                    d
                }
            };
            let cube = bdd.cube(sub, mask);
            match out.iter_mut().find(|(t, _)| *t == d) {
                Some((_, g)) => *g = bdd.or(*g, cube),
                None => out.push((d, cube)),
            }
            if sub == mask {
                break;
            }
            sub = sub.wrapping_sub(mask) & mask;
        }
        out.sort_by_key(|(d, _)| *d);
        edges.push(out);
        s += 1;
    }
    let accepting = states.iter().map(is_true).collect();
    Ok(Raw {
        bdd,
        initial: 0,
        accepting,
        edges,
    })
}

/// Marks as accepting every state from which all infinite paths reach acceptance, and makes
/// accepting states absorbing (a `true` self-loop).
pub(crate) fn close_good_prefixes(raw: &mut Raw) {
    let n = raw.accepting.len();
    let mut preds: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut pending: Vec<usize> = vec![0; n];
    for (s, out) in raw.edges.iter().enumerate() {
        pending[s] = out.len();
        for (d, _) in out {
            preds[*d].push(s);
        }
    }
    let mut good = raw.accepting.clone();
    let mut work: Vec<usize> = (0..n).filter(|&s| good[s]).collect();
    while let Some(g) = work.pop() {
        for &p in &preds[g] {
            if good[p] {
                continue;
            }
            pending[p] -= 1;
            if pending[p] == 0 {
                good[p] = true;
                work.push(p);
            }
        }
    }
    for (s, &g) in good.iter().enumerate() {
        if g {
            raw.accepting[s] = true;
            raw.edges[s] = vec![(s, TRUE)];
        }
    }
}
