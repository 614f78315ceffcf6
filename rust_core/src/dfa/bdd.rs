//! A small reduced ordered BDD manager: the canonical guard algebra used while building and
//! minimising automata (equal guards have equal ids), plus an irredundant DNF extraction
//! (Minato–Morreale ISOP, "Finding all simple disjunctive decompositions using irredundant
//! sum-of-products forms", ICCAD 1993) for printing guards. Variable `i` is letter bit `i`.

use std::collections::HashMap;

use super::guard::Cube;

/// A BDD node id: [`FALSE`], [`TRUE`] or an internal node of one [`Bdd`] manager.
pub type BddId = u32;

/// The constant false function.
pub const FALSE: BddId = 0;
/// The constant true function.
pub const TRUE: BddId = 1;

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Op {
    And,
    Or,
    AndNot,
}

/// The node store with its unique and operation caches.
#[derive(Default, Clone)]
pub struct Bdd {
    /// (var, low, high); entries 0 and 1 are the terminals.
    nodes: Vec<(u32, BddId, BddId)>,
    unique: HashMap<(u32, BddId, BddId), BddId>,
    cache: HashMap<(Op, BddId, BddId), BddId>,
}

const TERMINAL_VAR: u32 = u32::MAX;

impl Bdd {
    /// An empty manager.
    pub fn new() -> Self {
        Bdd {
            nodes: vec![(TERMINAL_VAR, 0, 0), (TERMINAL_VAR, 1, 1)],
            unique: HashMap::new(),
            cache: HashMap::new(),
        }
    }

    fn var_of(&self, f: BddId) -> u32 {
        self.nodes[f as usize].0
    }

    fn mk(&mut self, var: u32, lo: BddId, hi: BddId) -> BddId {
        if lo == hi {
            return lo;
        }
        if let Some(&id) = self.unique.get(&(var, lo, hi)) {
            return id;
        }
        let id = self.nodes.len() as BddId;
        self.nodes.push((var, lo, hi));
        self.unique.insert((var, lo, hi), id);
        id
    }

    fn cofactors(&self, f: BddId, var: u32) -> (BddId, BddId) {
        let (v, lo, hi) = self.nodes[f as usize];
        if v == var {
            (lo, hi)
        } else {
            (f, f)
        }
    }

    fn apply(&mut self, op: Op, a: BddId, b: BddId) -> BddId {
        match op {
            Op::And => {
                if a == FALSE || b == FALSE {
                    return FALSE;
                }
                if a == TRUE {
                    return b;
                }
                if b == TRUE || a == b {
                    return a;
                }
            }
            Op::Or => {
                if a == TRUE || b == TRUE {
                    return TRUE;
                }
                if a == FALSE {
                    return b;
                }
                if b == FALSE || a == b {
                    return a;
                }
            }
            Op::AndNot => {
                if a == FALSE || b == TRUE || a == b {
                    return FALSE;
                }
                if b == FALSE {
                    return a;
                }
            }
        }
        let key = match op {
            Op::And | Op::Or if a > b => (op, b, a),
            _ => (op, a, b),
        };
        if let Some(&r) = self.cache.get(&key) {
            return r;
        }
        let var = self.var_of(a).min(self.var_of(b));
        let (a0, a1) = self.cofactors(a, var);
        let (b0, b1) = self.cofactors(b, var);
        let lo = self.apply(op, a0, b0);
        let hi = self.apply(op, a1, b1);
        let r = self.mk(var, lo, hi);
        self.cache.insert(key, r);
        r
    }

    /// `a ∧ b`.
    pub fn and(&mut self, a: BddId, b: BddId) -> BddId {
        self.apply(Op::And, a, b)
    }

    /// `a ∨ b`.
    pub fn or(&mut self, a: BddId, b: BddId) -> BddId {
        self.apply(Op::Or, a, b)
    }

    /// `a ∧ ¬b`.
    pub fn and_not(&mut self, a: BddId, b: BddId) -> BddId {
        self.apply(Op::AndNot, a, b)
    }

    /// The cube fixing the variables in `mask` to the bits of `letter` (others free).
    pub fn cube(&mut self, letter: u64, mask: u64) -> BddId {
        let mut f = TRUE;
        for var in (0..64u32).rev().filter(|v| (mask >> v) & 1 == 1) {
            f = if (letter >> var) & 1 == 1 {
                self.mk(var, FALSE, f)
            } else {
                self.mk(var, f, FALSE)
            };
        }
        f
    }

    /// Whether `letter` satisfies `f`.
    pub fn eval(&self, mut f: BddId, letter: u64) -> bool {
        while f > TRUE {
            let (v, lo, hi) = self.nodes[f as usize];
            f = if (letter >> v) & 1 == 1 { hi } else { lo };
        }
        f == TRUE
    }

    /// The numerically smallest satisfying letter (unconstrained bits zero), if any.
    pub fn min_letter(&self, f: BddId) -> Option<u64> {
        fn go(b: &Bdd, f: BddId, memo: &mut HashMap<BddId, Option<u64>>) -> Option<u64> {
            if f == FALSE {
                return None;
            }
            if f == TRUE {
                return Some(0);
            }
            if let Some(&m) = memo.get(&f) {
                return m;
            }
            let (v, lo, hi) = b.nodes[f as usize];
            let l = go(b, lo, memo);
            let h = go(b, hi, memo).map(|x| x | (1u64 << v));
            let r = match (l, h) {
                (Some(x), Some(y)) => Some(x.min(y)),
                (x, y) => x.or(y),
            };
            memo.insert(f, r);
            r
        }
        go(self, f, &mut HashMap::new())
    }

    /// An irredundant sum of products equal to `f`, cubes sorted.
    pub fn isop(&mut self, f: BddId) -> Vec<Cube> {
        let mut memo = HashMap::new();
        let (mut cubes, g) = self.isop_rec(f, f, &mut memo);
        debug_assert_eq!(g, f);
        cubes.sort();
        cubes.dedup();
        cubes
    }

    #[allow(clippy::type_complexity)]
    fn isop_rec(
        &mut self,
        lower: BddId,
        upper: BddId,
        memo: &mut HashMap<(BddId, BddId), (Vec<Cube>, BddId)>,
    ) -> (Vec<Cube>, BddId) {
        if lower == FALSE {
            return (Vec::new(), FALSE);
        }
        if upper == TRUE {
            return (vec![Cube::default()], TRUE);
        }
        if let Some(r) = memo.get(&(lower, upper)) {
            return r.clone();
        }
        let var = self.var_of(lower).min(self.var_of(upper));
        let (l0, l1) = self.cofactors(lower, var);
        let (u0, u1) = self.cofactors(upper, var);
        let a0 = self.and_not(l0, u1);
        let (c0, r0) = self.isop_rec(a0, u0, memo);
        let a1 = self.and_not(l1, u0);
        let (c1, r1) = self.isop_rec(a1, u1, memo);
        let s0 = self.and_not(l0, r0);
        let s1 = self.and_not(l1, r1);
        let ls = self.or(s0, s1);
        let us = self.and(u0, u1);
        let (cs, rs) = self.isop_rec(ls, us, memo);
        let bit = 1u64 << var;
        let mut cubes: Vec<Cube> = c0
            .into_iter()
            .map(|c| Cube {
                positive: c.positive,
                negative: c.negative | bit,
            })
            .collect();
        cubes.extend(c1.into_iter().map(|c| Cube {
            positive: c.positive | bit,
            negative: c.negative,
        }));
        cubes.extend(cs);
        let lo = self.or(r0, rs);
        let hi = self.or(r1, rs);
        let r = self.mk(var, lo, hi);
        memo.insert((lower, upper), (cubes.clone(), r));
        (cubes, r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Truth table of `f` over `n` variables.
    fn table(b: &Bdd, f: BddId, n: u32) -> Vec<bool> {
        (0..1u64 << n).map(|l| b.eval(f, l)).collect()
    }

    #[test]
    fn canonical_and_isop_exact() {
        let mut b = Bdd::new();
        // Every function of 3 variables: build from minterms, check canonicity and ISOP.
        let mut seen = HashMap::new();
        for tt in 0u32..256 {
            let mut f = FALSE;
            for l in 0..8u64 {
                if (tt >> l) & 1 == 1 {
                    let c = b.cube(l, 0b111);
                    f = b.or(f, c);
                }
            }
            assert!(
                seen.insert(f, tt).is_none(),
                "distinct functions share a node"
            );
            let cubes = b.isop(f);
            let back: Vec<bool> = (0..8u64)
                .map(|l| cubes.iter().any(|c| c.holds(l)))
                .collect();
            assert_eq!(back, table(&b, f, 3));
            // Irredundant: dropping any cube changes the function.
            for i in 0..cubes.len() {
                let fewer: Vec<bool> = (0..8u64)
                    .map(|l| cubes.iter().enumerate().any(|(j, c)| j != i && c.holds(l)))
                    .collect();
                assert_ne!(fewer, back);
            }
            let min = (0..8u64).find(|&l| (tt >> l) & 1 == 1);
            assert_eq!(b.min_letter(f), min);
        }
    }
}
