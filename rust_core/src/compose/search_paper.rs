//! `paper`: Alg. 2 as written. Depth-first over D'; at each node the successors are tried in a
//! random order (ChaCha8 seeded with the search seed); for a successor the skills of Ξ_{q→q'} are
//! tried in order and the first that verifies is kept (lines 7-11; in `proven` mode first each
//! with a smaller piece budget, then the undecided ones with the full budget, in order:
//! [`Ctx::first_verified`]); if the subtree below it
//! fails, the successor is removed and the search moves on or backtracks (lines 12-18) — no
//! other skill is tried for that edge (the incompleteness of Remark 1 b.ii).

use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use super::leg::{LegKind, LegRunner, LegSpec};
use super::outcome::ChosenLeg;
use super::search::Ctx;
use super::ComposeError;
use crate::dynamics::noise::seeded_rng;

/// The search from `root` with start `start`.
pub fn run<R: LegRunner>(
    ctx: &mut Ctx<'_, R>,
    root: usize,
    start: &R::Start,
) -> Result<Option<Vec<ChosenLeg>>, ComposeError> {
    let mut rng = seeded_rng(ctx.params.seed, 0x5ea7c4);
    dfs(ctx, &mut rng, root, start)
}

fn dfs<R: LegRunner>(
    ctx: &mut Ctx<'_, R>,
    rng: &mut ChaCha8Rng,
    node: usize,
    start: &R::Start,
) -> Result<Option<Vec<ChosenLeg>>, ComposeError> {
    if ctx.graph.is_accepting(ctx.graph.state(node)) {
        return Ok(Some(vec![]));
    }
    let mut kids = ctx.graph.children(node);
    kids.shuffle(rng);
    for (child, edge) in kids {
        let specs = ctx.candidates(edge).into_iter().map(|skill| LegSpec {
            kind: LegKind::Edge { edge },
            skill,
        });
        let Some(found) = ctx.first_verified(node, start, specs)? else {
            return Ok(None);
        };
        if let Some((spec, out)) = found {
            let leg = ctx.chosen(spec, &out);
            let end = out.end.clone().expect("a verified leg has an end set");
            if let Some(rest) = dfs(ctx, rng, child, &end)? {
                return Ok(Some(std::iter::once(leg).chain(rest).collect()));
            }
        }
        if ctx.exhausted() {
            return Ok(None);
        }
    }
    Ok(None)
}
