//! What to try after a failed verification: the diagnosis' `hints`, each derived from the
//! failure data (the search mode against the legs it left untried, legs that ran out of
//! horizon, a failing set that meets a region by less than its padding, the run budget; in
//! `proven` mode the proof's budgets instead of samples and ε, which do not enter a proof), as a
//! typed [`Hint`] naming the parameter and the value worth a try, with the reason.

use serde::{Deserialize, Serialize};

use super::schema::ParamsDoc;
use crate::compose::leg::LegVerdict;
use crate::compose::outcome::{Attempt, FailedLeg};
use crate::compose::SearchMode;
use crate::reach::Mode;

/// One suggestion of a diagnosis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Hint {
    /// Another search mode (`--search`).
    Search {
        /// The mode worth a try.
        search: SearchMode,
        /// Why, from the failure data.
        because: String,
    },
    /// A larger horizon bound H̄ (`--horizon`).
    Horizon {
        /// The bound worth a try.
        horizon: usize,
        /// Why.
        because: String,
    },
    /// Tighter sets: smaller ε with more samples (`--eps`, `--samples`).
    Resolution {
        /// ε worth a try.
        epsilon: f64,
        /// M worth a try.
        samples: usize,
        /// Why.
        because: String,
    },
    /// Another propagation mode (`--mode`).
    Mode {
        /// The mode worth a try.
        mode: Mode,
        /// Why.
        because: String,
    },
    /// Larger proof budgets in `proven` mode (`--proof-pieces`, `--proof-errors`,
    /// `--proof-grid`).
    Proof {
        /// The piece budget worth a try.
        max_pieces: usize,
        /// The error generators per piece worth a try.
        max_errors: usize,
        /// The initial grid of X0 worth a try.
        grid: [usize; 3],
        /// Why: the leg and step the proof failed at.
        because: String,
    },
    /// A larger run budget (`max_runs`).
    MaxRuns {
        /// The budget worth a try.
        max_runs: usize,
        /// Why.
        because: String,
    },
}

/// The hints of a search that found no strategy (none when `verified`).
pub fn hints(
    verified: bool,
    params: &ParamsDoc,
    attempts: &[Attempt],
    failed: Option<&FailedLeg>,
    budget_exhausted: bool,
) -> Vec<Hint> {
    if verified || attempts.is_empty() {
        return vec![];
    }
    let mut out = vec![];
    let proven = params.mode == Mode::Proven;
    let failures = attempts
        .iter()
        .filter(|a| a.verdict.horizon().is_none())
        .count();
    if params.search == SearchMode::Paper && failures > 0 {
        let order = if proven {
            "each one proven"
        } else {
            "most probable first"
        };
        out.push(Hint::Search {
            search: SearchMode::Best,
            because: format!(
                "the paper search keeps the first verifying skill of each edge and follows one \
                 random successor; {failures} of its {} legs failed, and best-first search \
                 tries every candidate skill and self-loop prefix, {order}",
                attempts.len()
            ),
        });
    }
    let short = attempts
        .iter()
        .filter(|a| matches!(a.verdict, LegVerdict::NotReached { .. }))
        .count();
    if short > 0 {
        let horizon = 2 * params.horizon_bound;
        out.push(Hint::Horizon {
            horizon,
            because: format!(
                "{short} legs did not reach their guard within H̄ = {}",
                params.horizon_bound
            ),
        });
    }
    if proven {
        out.extend(proof(params, attempts));
    } else if let Some(h) = failed.and_then(|f| resolution(params, attempts, f)) {
        out.push(h);
    }
    let far = attempts.iter().any(|a| {
        a.node != 0
            && matches!(&a.verdict, LegVerdict::Failed { condition, .. } if condition == "stay")
    });
    if params.mode == Mode::Step && failures > 0 {
        out.push(Hint::Mode {
            mode: Mode::Segment,
            because: "step mode adds the whole noise box at every step; segment mode propagates \
                      sampled noise, so its sets are smaller (the paper's convention, not a \
                      theorem)"
                .into(),
        });
    } else if params.mode == Mode::Segment && far {
        out.push(Hint::Mode {
            mode: Mode::Trajectory,
            because: "a leg after the first left its stay region; trajectory mode carries the \
                      same particles through the strategy instead of resampling each leg's \
                      start set"
                .into(),
        });
    }
    if budget_exhausted {
        out.push(Hint::MaxRuns {
            max_runs: 2 * params.max_runs,
            because: format!(
                "the search stopped after max_runs = {} leg runs",
                params.max_runs
            ),
        });
    }
    out
}

/// The proof-budget hint of `proven` mode when a proof failed (its budget exhausted, or the reach
/// guard not on every piece by H̄): twice the pieces, twice the error generators and a grid
/// twice as fine in x and y, naming the first failure's leg and step.
fn proof(params: &ParamsDoc, attempts: &[Attempt]) -> Option<Hint> {
    let (count, first) = attempts
        .iter()
        .filter_map(|a| match &a.verdict {
            LegVerdict::Failed {
                condition, reason, ..
            } if condition == "proof_budget" || condition == "proof_reach" => Some(reason),
            _ => None,
        })
        .fold((0usize, None), |(n, f), r| (n + 1, f.or(Some(r))));
    let first = first?;
    let p = params.proof.unwrap_or_default();
    Some(Hint::Proof {
        max_pieces: 2 * p.max_pieces,
        max_errors: 2 * p.max_errors,
        grid: [2 * p.grid[0], 2 * p.grid[1], p.grid[2]],
        because: format!(
            "{count} legs were not proven (first: {first}); in proven mode samples and ε do not \
             enter the proof: more pieces, error generators per piece (keeping the correlations \
             the last approach needs) or a finer grid of X0 tighten it"
        ),
    })
}

/// A resolution hint when the failing set meets a region named by the failure by less than its
/// padding (the sampled hull itself keeps clear of it).
fn resolution(params: &ParamsDoc, attempts: &[Attempt], f: &FailedLeg) -> Option<Hint> {
    let LegVerdict::Failed { step, regions, .. } = &attempts.get(f.attempt)?.verdict else {
        return None;
    };
    let set = f.steps.iter().find(|s| s.step == *step)?;
    let (region, depth) = regions
        .iter()
        .filter_map(|r| set.clearance.get(r).map(|&c| (r, -c)))
        .filter(|&(_, depth)| depth >= 0.0 && depth < set.padding)
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    Some(Hint::Resolution {
        epsilon: params.epsilon / 2.0,
        samples: 4 * params.samples,
        because: format!(
            "the set of step {step} meets region {region} by {depth:.3} m, less than its padding \
             of {:.3} m: with a smaller ε (and more samples to estimate it) it may clear it",
            set.padding
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn params(search: &str, mode: &str) -> ParamsDoc {
        serde_json::from_value(json!({
            "samples": 5000, "epsilon": 0.03, "horizon_bound": 50, "mode": mode,
            "search": search, "seed": 0, "scaling": {"position": 1.0, "heading": 1.0},
            "confidence": 0.9996, "noise_bound": 0.002, "robot_radius": 0.1,
            "prefix_lengths": [2, 4, 8, 16], "max_runs": 2000, "record_hulls": true,
            "precision": "f64"
        }))
        .unwrap()
    }

    fn failed_attempt(node: usize) -> Attempt {
        serde_json::from_value(json!({
            "node": node, "path": [0], "kind": {"kind": "edge", "edge": 0}, "skill": 1,
            "from_state": 0, "to_state": 1, "verdict": {"kind": "failed", "step": 2,
            "condition": "stay", "regions": ["l3"], "leaves_workspace": false, "reason": "r"},
            "cached": false
        }))
        .unwrap()
    }

    fn leg(clearance: f64) -> FailedLeg {
        serde_json::from_value(json!({"attempt": 0, "steps": [{
            "step": 2, "status": "violates", "polygon": [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            "padding": 0.03, "clearance": {"l3": clearance, "l1": 2.0}
        }]}))
        .unwrap()
    }

    #[test]
    fn a_set_meeting_a_region_only_through_its_padding_suggests_resolution() {
        let p = params("complete", "segment");
        let a = [failed_attempt(0)];
        let h = hints(false, &p, &a, Some(&leg(-0.01)), false);
        assert!(
            matches!(&h[..], [Hint::Resolution { epsilon, samples: 20000, because }]
            if (*epsilon - 0.015).abs() < 1e-12 && because.contains("region l3 by 0.010 m"))
        );
        // The hull itself inside the region (depth = padding): no resolution hint.
        assert!(hints(false, &p, &a, Some(&leg(-0.03)), false).is_empty());
        assert!(hints(true, &p, &a, Some(&leg(-0.01)), false).is_empty());
    }

    #[test]
    fn a_failed_proof_suggests_the_proof_budgets_not_samples() {
        let mut p = params("paper", "proven");
        p.proof = Some(crate::compose::proof_runner::ProofParams::default());
        let mut a = failed_attempt(0);
        a.verdict = LegVerdict::Failed {
            step: 27,
            condition: "proof_budget".into(),
            regions: vec![],
            leaves_workspace: false,
            reason: "not proven: piece budget of 20000 exhausted at leg 1 step 27".into(),
        };
        let h = hints(false, &p, &[a], Some(&leg(-0.01)), false);
        let text = serde_json::to_string(&h).unwrap();
        assert!(
            !text.contains("most probable") && !text.contains("resolution"),
            "{text}"
        );
        assert!(matches!(&h[..], [Hint::Search { .. }, Hint::Proof {
            max_pieces: 40_000, max_errors: 512, grid: [10, 10, 1], because }]
            if because.contains("leg 1 step 27")));
    }

    #[test]
    fn search_mode_and_budget_hints_follow_the_failure() {
        let a = [failed_attempt(3)];
        let h = hints(false, &params("paper", "segment"), &a, None, true);
        let kinds: Vec<_> = h
            .iter()
            .map(|h| serde_json::to_value(h).unwrap()["kind"].clone())
            .collect();
        assert_eq!(kinds, [json!("search"), json!("mode"), json!("max_runs")]);
        assert!(matches!(
            h[1],
            Hint::Mode {
                mode: Mode::Trajectory,
                ..
            }
        ));
        assert!(matches!(h[2], Hint::MaxRuns { max_runs: 4000, .. }));
        let step = hints(false, &params("best", "step"), &a, None, false);
        assert!(matches!(
            &step[..],
            [Hint::Mode {
                mode: Mode::Segment,
                ..
            }]
        ));
    }
}
