//! The strategy's structure by the time semantics (`docs/semantics.md`), checked before any
//! re-run so that a forged strategy is named by the rule it breaks: a jump only as leg 0, and
//! there exactly when X0 ⊄ X_{q0→q0} or q0 has no self-loop (and then X0 inside the jump's edge
//! guard); an edge leg from the current state with a candidate skill of the edge, `1 ≤ H ≤ H̄`,
//! and `H = 1` when its source has no self-loop; a prefix leg only on a self-loop of the current
//! state with `H` its length; states chaining from q0 to an accepting state; the skill hashes
//! those of the skills given.

use super::diff::Mismatch;
use super::schema::Certificate;
use crate::compose::leg::{GuardRef, LegKind, LegRunner};
use crate::compose::{ComposeError, ComposeSkill, TaskGraph};

/// The first structural rule `cert`'s strategy breaks over `graph` (skills `used`, in the
/// certificate's order), using `runner` for the guard tests of X0; `None` when it breaks none.
/// A diagnosis (`verified = false`) must have an empty strategy.
pub fn first_violation<R: LegRunner>(
    cert: &Certificate,
    graph: &TaskGraph,
    used: &[ComposeSkill],
    runner: &mut R,
) -> Result<Option<Mismatch>, ComposeError> {
    if !cert.verified {
        return Ok((!cert.strategy.is_empty()).then(|| {
            Mismatch::new(
                "strategy",
                format!("{} legs", cert.strategy.len()),
                "no legs in a diagnosis (verified = false)",
            )
        }));
    }
    let q0 = graph.dfa.initial();
    let x0 = runner.initial();
    // Whether leg 0 must be a jump: X0 ⊄ X_{q0→q0}, or q0 has no self-loop.
    let stay = if graph.has_self_loop(q0) {
        Some(runner.start_in(&x0, GuardRef::Stay { state: q0 })?)
    } else {
        None
    };
    let jump_needed = !stay.as_ref().is_some_and(|t| t.holds);
    let mut state = q0;
    for (k, leg) in cert.strategy.iter().enumerate() {
        let f = |name: &str| format!("strategy[{k}].{name}");
        let kind_text = serde_json::to_string(&leg.kind).unwrap_or_default();
        if leg.from_state != state {
            return Ok(Some(Mismatch::new(
                f("from_state"),
                leg.from_state,
                format!("{state} (the state the previous legs end in)"),
            )));
        }
        // Leg 0's initial condition.
        if k == 0 {
            match (leg.kind, jump_needed) {
                (LegKind::Jump { .. }, false) => {
                    return Ok(Some(Mismatch::new(
                        f("kind"),
                        kind_text,
                        "a moving leg: X0 lies inside X_(q0->q0), so reading L(x_0) keeps q0 and \
                         no jump is taken",
                    )))
                }
                (LegKind::Jump { .. }, true) => {}
                (_, true) => {
                    let why = match &stay {
                        None => format!("q{q0} has no self-loop"),
                        Some(t) => format!("X0 is not inside X_(q{q0}->q{q0}): {}", t.reason),
                    };
                    return Ok(Some(Mismatch::new(
                        f("kind"),
                        kind_text,
                        format!("a jump out of q{q0} (or no strategy): {why}"),
                    )));
                }
                (_, false) => {}
            }
        } else if matches!(leg.kind, LegKind::Jump { .. }) {
            return Ok(Some(Mismatch::new(
                f("kind"),
                kind_text,
                "a moving leg: a jump (H = 0) is only possible as leg 0, on reading L(x_0)",
            )));
        }
        let target = match leg.kind {
            LegKind::Edge { edge } | LegKind::Jump { edge } => {
                let Some(e) = graph.edges.get(edge) else {
                    return Ok(Some(Mismatch::new(
                        f("kind.edge"),
                        edge,
                        format!("an edge index < {}", graph.edges.len()),
                    )));
                };
                if e.source != state {
                    return Ok(Some(Mismatch::new(
                        f("kind.edge"),
                        format!("{edge} (q{} -> q{})", e.source, e.target),
                        format!("an edge out of q{state}"),
                    )));
                }
                e.target
            }
            LegKind::Prefix { state: q, steps } => {
                if q != state || !graph.has_self_loop(q) || graph.is_accepting(q) {
                    return Ok(Some(Mismatch::new(
                        f("kind.state"),
                        q,
                        format!(
                            "the current state q{state} with a self-loop, not accepting (a prefix \
                             follows the current state's self-loop)"
                        ),
                    )));
                }
                if steps != leg.horizon || steps == 0 {
                    return Ok(Some(Mismatch::new(f("horizon"), leg.horizon, steps.max(1))));
                }
                q
            }
        };
        if leg.to_state != target {
            return Ok(Some(Mismatch::new(f("to_state"), leg.to_state, target)));
        }
        match (leg.kind, &leg.skill) {
            (LegKind::Jump { edge }, skill) => {
                if let Some(s) = skill {
                    return Ok(Some(Mismatch::new(
                        f("skill"),
                        s,
                        "null (a jump runs no skill)",
                    )));
                }
                if leg.horizon != 0 {
                    return Ok(Some(Mismatch::new(f("horizon"), leg.horizon, 0)));
                }
                let t = runner.start_in(&x0, GuardRef::Edge { edge })?;
                if !t.holds {
                    return Ok(Some(Mismatch::new(
                        f("kind"),
                        kind_text,
                        format!("no jump: X0 is not inside the edge's guard ({})", t.reason),
                    )));
                }
            }
            (_, None) => {
                return Ok(Some(Mismatch::new(f("skill"), "null", "a skill")));
            }
            (kind, Some(name)) => {
                let Some(i) = used.iter().position(|s| &s.name == name) else {
                    return Ok(Some(Mismatch::new(
                        f("skill"),
                        name,
                        "one of the certificate's skills",
                    )));
                };
                let allowed = match kind {
                    LegKind::Edge { edge } => graph.candidates[edge].clone(),
                    _ => graph.loop_skills(state),
                };
                if !allowed.contains(&i) {
                    let names: Vec<&str> = allowed.iter().map(|&c| used[c].name.as_str()).collect();
                    return Ok(Some(Mismatch::new(
                        f("skill"),
                        name,
                        format!("a candidate skill of the leg ({})", names.join(", ")),
                    )));
                }
                if leg.skill_hash.as_deref() != Some(used[i].hash.as_str()) {
                    return Ok(Some(Mismatch::new(
                        f("skill_hash"),
                        leg.skill_hash.as_deref().unwrap_or("null"),
                        &used[i].hash,
                    )));
                }
                if let LegKind::Edge { .. } = kind {
                    let hb = cert.parameters.horizon_bound;
                    let max = if graph.has_self_loop(state) { hb } else { 1 };
                    if leg.horizon == 0 || leg.horizon > max {
                        return Ok(Some(Mismatch::new(
                            f("horizon"),
                            leg.horizon,
                            format!("1 ..= {max}"),
                        )));
                    }
                }
            }
        }
        state = target;
    }
    if !graph.is_accepting(state) {
        return Ok(Some(Mismatch::new(
            "strategy",
            format!("legs ending in q{state}"),
            "legs ending in an accepting state",
        )));
    }
    Ok(None)
}
