//! Proven tubes: a chain of legs proven on pieces of X0. Each piece is propagated on its own and
//! never merged; when a piece's set fails the leg's stay guard, its snapshot at the leg's start
//! is bisected along the start coordinate that is widest at the failing step and both halves
//! are propagated again (an exact split of the start symbol, so the halves' sets are sound
//! enclosures of subsets of the parent's). Every set is checked with the existing exact region
//! tests ([`crate::reach::check_answers`], [`crate::reach::guard_on_set`]) against the guards of
//! `docs/semantics.md` (the caller passes the checked stay and reach guards). A leg ends at the
//! first step where the reach guard holds on every piece. A budget exhausted, or a leg that has
//! not reached by its step bound, is a [`ProofVerdict::Failed`] naming the leg and the step.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use super::closed_loop::{ProvableSkill, StageTimes};
use super::error::ProofError;
use super::piece::Piece;
use crate::dynamics::State;
use crate::geometry::Layout;
use crate::reach::{check_answers, guard_on_set, BoxSet, Dnf};

/// One leg of a chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ProofLeg {
    /// Index into the skills.
    pub skill: usize,
    /// The guard every set before the leg's last must satisfy.
    pub stay: Dnf,
    /// The guard the last set must satisfy.
    pub reach: Dnf,
    /// The step bound H̄.
    pub max_steps: usize,
}

/// Options of a proof.
#[derive(Debug, Clone, PartialEq)]
pub struct ProofOptions {
    /// The noise bound V (per component, `|ν_i| ≤ V`).
    pub noise: f64,
    /// The initial split of X0 per coordinate.
    pub grid: [usize; 3],
    /// The most pieces alive at once.
    pub max_pieces: usize,
    /// The most error generators a piece keeps (the rest are boxed).
    pub max_errors: usize,
    /// Keep every step's pieces in the report.
    pub record: bool,
}

impl Default for ProofOptions {
    fn default() -> Self {
        ProofOptions {
            noise: 0.002,
            grid: [5, 5, 1],
            max_pieces: 20_000,
            // 256: the smallest budget that proves the three paper tasks with the provable
            // skill set (docs/proven.md, "Error symbols"; 64 left the hardware task's leg into
            // ℓ1 unproven at step 27, 128 at step 33).
            max_errors: 256,
            record: false,
        }
    }
}

impl ProofOptions {
    /// Checks the options (a [`ProofError::Param`] naming the field).
    pub fn validate(&self) -> Result<(), ProofError> {
        let bad = |field, requirement, value: String| {
            Err(ProofError::Param {
                field,
                requirement,
                value,
            })
        };
        if !(self.noise.is_finite() && self.noise >= 0.0) {
            return bad("noise", "finite and >= 0", self.noise.to_string());
        }
        if self.grid.iter().any(|&g| g == 0 || g > 1000) {
            return bad(
                "grid",
                "1..=1000 per coordinate",
                format!("{:?}", self.grid),
            );
        }
        if self.max_pieces == 0 {
            return bad("max_pieces", ">= 1", "0".into());
        }
        Ok(())
    }
}

/// One step of a leg.
#[derive(Debug, Clone, PartialEq)]
pub struct StepReport {
    /// The step within the leg (1-based).
    pub step: usize,
    /// Pieces alive.
    pub pieces: usize,
    /// Lower corner of the union's interval hull.
    pub lower: State,
    /// Upper corner.
    pub upper: State,
    /// The largest piece width per coordinate.
    pub max_piece_width: [f64; 3],
    /// Mean straddling hidden neurons per piece.
    pub straddling: f64,
    /// Pieces on which the reach guard holds.
    pub reached: usize,
}

/// One leg's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct LegReport {
    /// The leg index.
    pub leg: usize,
    /// The skill's name.
    pub skill: String,
    /// H, when the reach guard held on every piece.
    pub horizon: Option<usize>,
    /// Per step.
    pub steps: Vec<StepReport>,
    /// Bisections made in this leg.
    pub splits: usize,
    /// Seconds per stage (summed over threads).
    pub times: StageTimes,
    /// Wall seconds of the leg.
    pub seconds: f64,
}

/// The verdict of a proof.
#[derive(Debug, Clone, PartialEq)]
pub enum ProofVerdict {
    /// Every leg reached with every set in its guards.
    Proven,
    /// A leg failed.
    Failed {
        /// The leg.
        leg: usize,
        /// The step (within the leg).
        step: usize,
        /// Why.
        reason: String,
    },
}

/// The result of [`prove_chain`].
#[derive(Debug, Clone, PartialEq)]
pub struct ProofReport {
    /// The verdict.
    pub verdict: ProofVerdict,
    /// Per leg (up to the failing one).
    pub legs: Vec<LegReport>,
    /// When recorded: per leg, per step `0..=H`, the pieces.
    pub tubes: Vec<Vec<Vec<Piece>>>,
    /// Wall seconds.
    pub seconds: f64,
}

struct Check {
    stay: bool,
    reach: bool,
}

fn check(layout: &Layout, leg: &ProofLeg, piece: &Piece, times: &mut StageTimes) -> Check {
    let t0 = Instant::now();
    let checks = check_answers(layout, 0.0, &piece.project());
    let out = Check {
        stay: guard_on_set(&leg.stay, &checks).holds(),
        reach: guard_on_set(&leg.reach, &checks).holds(),
    };
    times.guards += t0.elapsed().as_secs_f64();
    out
}

/// The sub-boxes of `x0` on a grid.
pub fn grid_pieces(x0: &BoxSet, grid: [usize; 3]) -> Vec<Piece> {
    let (lo, hi) = (x0.lower(), x0.upper());
    let edge = |i: usize, k: usize| {
        if k == grid[i] {
            hi[i]
        } else {
            lo[i] + (hi[i] - lo[i]) * k as f64 / grid[i] as f64
        }
    };
    let mut out = vec![];
    for a in 0..grid[0] {
        for b in 0..grid[1] {
            for c in 0..grid[2] {
                let l = [edge(0, a), edge(1, b), edge(2, c)];
                let u = [edge(0, a + 1), edge(1, b + 1), edge(2, c + 1)];
                out.push(Piece::from_box(l, u));
            }
        }
    }
    out
}

/// Pieces `(snapshot, current, reached)` grown from one snapshot, or the step the budget ran out;
/// with the stage times either way.
type Grown = (Result<Vec<(Piece, Piece, bool)>, usize>, StageTimes);

struct LegRun<'a> {
    layout: &'a Layout,
    skill: &'a ProvableSkill,
    leg: &'a ProofLeg,
    opts: &'a ProofOptions,
    offset: u32,
    alive: AtomicUsize,
    splits: AtomicUsize,
}

impl LegRun<'_> {
    fn advance(&self, p: &Piece, t: usize, times: &mut StageTimes) -> Piece {
        p.step(
            self.skill,
            self.opts.noise,
            self.offset + t as u32,
            self.opts.max_errors,
            times,
        )
    }

    /// Propagates `snapshot` to step `t`, bisecting on stay failures; `Err(step)` when the
    /// budget is exhausted at that step.
    #[allow(clippy::type_complexity)]
    fn grow(
        &self,
        snapshot: Piece,
        t: usize,
        times: &mut StageTimes,
    ) -> Result<Vec<(Piece, Piece, bool)>, usize> {
        let mut stack = vec![snapshot];
        let mut out = vec![];
        'outer: while let Some(s) = stack.pop() {
            let mut p = s.clone();
            let mut reach = false;
            for k in 1..=t {
                p = self.advance(&p, k, times);
                let c = check(self.layout, self.leg, &p, times);
                // The stay guard at every step, the last included: whether a set that is in
                // the reach guard but not the stay guard is admissible depends on every other
                // piece reaching at the same step, which is decided by the caller.
                if !c.stay {
                    if self.alive.fetch_add(1, Ordering::Relaxed) + 1 > self.opts.max_pieces {
                        return Err(k);
                    }
                    self.splits.fetch_add(1, Ordering::Relaxed);
                    let (a, b) = s.split(p.widest_start());
                    stack.push(a);
                    stack.push(b);
                    continue 'outer;
                }
                reach = c.reach;
            }
            out.push((s, p, reach));
        }
        Ok(out)
    }
}

/// One leg proven from given pieces: [`prove_leg`]'s answer.
#[derive(Debug, Clone, PartialEq)]
pub struct LegProof {
    /// The leg's report (its `horizon` is set when the leg was proven).
    pub report: LegReport,
    /// Why the leg is not proven (`None` when it is).
    pub failure: Option<ProofVerdict>,
    /// The pieces at the leg's last step, when proven (the next leg's start).
    pub end: Vec<Piece>,
    /// When `opts.record`: per step `0..=H`, the pieces.
    pub tube: Vec<Vec<Piece>>,
}

/// Proves one leg (index `li` in its chain) with `skill` from `pieces`, whose noise symbols so
/// far are those of global steps `1..=offset` (the leg's step `t` is global step `offset + t`).
/// The leg ends at the first step `t ≥ min_steps` where the reach guard holds on every piece
/// (`min_steps = 1` for a reach-avoid edge; a self-loop prefix of `n` steps passes its stay
/// guard as `reach` and `min_steps = max_steps = n`). `opts` is taken as validated.
/// `on_step(t, pieces, reached)` sees every completed step's pieces (and how many reach);
/// returning `false` stops the leg with a failure (a cancel).
#[allow(clippy::too_many_arguments)]
pub fn prove_leg(
    layout: &Layout,
    skill: &ProvableSkill,
    pieces: Vec<Piece>,
    leg: &ProofLeg,
    li: usize,
    opts: &ProofOptions,
    offset: u32,
    min_steps: usize,
    on_step: &mut dyn FnMut(usize, &[&Piece], usize) -> bool,
) -> LegProof {
    let t_leg = Instant::now();
    let run = LegRun {
        layout,
        skill,
        leg,
        opts,
        offset,
        alive: AtomicUsize::new(pieces.len()),
        splits: AtomicUsize::new(0),
    };
    let mut tube = vec![];
    if opts.record {
        tube.push(pieces.clone());
    }
    let mut cur: Vec<(Piece, Piece)> = pieces.into_iter().map(|p| (p.clone(), p)).collect();
    let mut lr = LegReport {
        leg: li,
        skill: skill.name().to_string(),
        horizon: None,
        steps: vec![],
        splits: 0,
        times: StageTimes::default(),
        seconds: 0.0,
    };
    let mut failure = None;
    for t in 1..=leg.max_steps {
        let stepped: Vec<(Piece, Piece, Check, StageTimes)> = std::mem::take(&mut cur)
            .into_par_iter()
            .map(|(s, p)| {
                let mut times = StageTimes::default();
                let q = run.advance(&p, t, &mut times);
                let c = check(layout, leg, &q, &mut times);
                (s, q, c, times)
            })
            .collect();
        let mut next = Vec::with_capacity(stepped.len());
        let mut redo = vec![];
        let mut reached = 0usize;
        for (s, q, c, times) in stepped {
            lr.times.add(&times);
            if c.stay || c.reach {
                reached += c.reach as usize;
                next.push((s, q, c.reach));
            } else {
                redo.push(s);
            }
        }
        // A set that is in the reach guard but not the stay guard is only admissible if
        // this is the leg's last step; re-split those when another piece has not reached.
        let all_reach = redo.is_empty() && reached == next.len() && t >= min_steps;
        if !all_reach {
            let mut keep = vec![];
            for (s, q, r) in next {
                if r && !check(layout, leg, &q, &mut lr.times).stay {
                    redo.push(s);
                } else {
                    keep.push((s, q, r));
                }
            }
            next = keep;
        }
        let grown: Vec<Grown> = redo
            .into_par_iter()
            .map(|s| {
                let mut times = StageTimes::default();
                (run.grow(s, t, &mut times), times)
            })
            .collect();
        for (g, times) in grown {
            lr.times.add(&times);
            match g {
                Ok(v) => next.extend(v),
                Err(step) => {
                    failure.get_or_insert(ProofVerdict::Failed {
                        leg: li,
                        step: t,
                        reason: format!(
                            "piece budget of {} exhausted at leg {li} step {t} (a re-propagated \
                             half failed the stay guard at step {step})",
                            opts.max_pieces
                        ),
                    });
                }
            }
        }
        if failure.is_some() {
            break;
        }
        let reached = next.iter().filter(|x| x.2).count();
        let mut lower = [f64::INFINITY; 3];
        let mut upper = [f64::NEG_INFINITY; 3];
        let mut widest = [0.0f64; 3];
        let mut strad = 0usize;
        for (_, q, _) in &next {
            let (l, u) = q.hull();
            for i in 0..3 {
                lower[i] = lower[i].min(l[i]);
                upper[i] = upper[i].max(u[i]);
                widest[i] = widest[i].max(u[i] - l[i]);
            }
            strad += q.straddling;
        }
        lr.steps.push(StepReport {
            step: t,
            pieces: next.len(),
            lower,
            upper,
            max_piece_width: widest,
            straddling: strad as f64 / next.len().max(1) as f64,
            reached,
        });
        let done = reached == next.len() && t >= min_steps;
        cur = next.into_iter().map(|(s, q, _)| (s, q)).collect();
        let refs: Vec<&Piece> = cur.iter().map(|(_, q)| q).collect();
        if !on_step(t, &refs, reached) {
            failure = Some(ProofVerdict::Failed {
                leg: li,
                step: t,
                reason: format!("cancelled after leg {li} step {t}"),
            });
            break;
        }
        if opts.record {
            tube.push(cur.iter().map(|(_, q)| q.clone()).collect());
        }
        if done {
            lr.horizon = Some(t);
            break;
        }
        if t == leg.max_steps {
            failure = Some(ProofVerdict::Failed {
                leg: li,
                step: t,
                reason: format!(
                    "the reach guard holds on {reached} of {} pieces at the step bound {t}",
                    cur.len()
                ),
            });
        }
    }
    if leg.max_steps == 0 {
        failure = Some(ProofVerdict::Failed {
            leg: li,
            step: 0,
            reason: "step bound 0".into(),
        });
    }
    lr.splits = run.splits.load(Ordering::Relaxed);
    lr.seconds = t_leg.elapsed().as_secs_f64();
    let end = if failure.is_none() {
        cur.into_iter().map(|(_, q)| q).collect()
    } else {
        vec![]
    };
    LegProof {
        report: lr,
        failure,
        end,
        tube,
    }
}

/// Proves the chain `legs` from X0 = `x0` (see the module docs). `layout` is the point-robot
/// layout of the by-kind labels ([`crate::compose::labels::verification_layout`]).
pub fn prove_chain(
    layout: &Layout,
    skills: &[ProvableSkill],
    x0: &BoxSet,
    legs: &[ProofLeg],
    opts: &ProofOptions,
) -> Result<ProofReport, ProofError> {
    opts.validate()?;
    for (i, l) in legs.iter().enumerate() {
        if l.skill >= skills.len() {
            return Err(ProofError::SkillIndex {
                leg: i,
                skill: l.skill,
                count: skills.len(),
            });
        }
    }
    let start = Instant::now();
    let mut pieces = grid_pieces(x0, opts.grid);
    let mut report = ProofReport {
        verdict: ProofVerdict::Proven,
        legs: vec![],
        tubes: vec![],
        seconds: 0.0,
    };
    let mut offset = 0u32;
    for (li, leg) in legs.iter().enumerate() {
        let out = prove_leg(
            layout,
            &skills[leg.skill],
            pieces,
            leg,
            li,
            opts,
            offset,
            1,
            &mut |_, _, _| true,
        );
        offset += out.report.horizon.unwrap_or(0) as u32;
        report.legs.push(out.report);
        if opts.record {
            report.tubes.push(out.tube);
        }
        if let Some(f) = out.failure {
            report.verdict = f;
            break;
        }
        pieces = out.end;
    }
    report.seconds = start.elapsed().as_secs_f64();
    Ok(report)
}
