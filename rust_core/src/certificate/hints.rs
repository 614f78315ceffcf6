//! What to try after a failed verification: the diagnosis' `hints`, each derived from the
//! failure data (the search mode against the legs it left untried, legs that ran out of
//! horizon, a failing set that meets a region by less than its padding, the run budget), as a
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
    let failures = attempts
        .iter()
        .filter(|a| a.verdict.horizon().is_none())
        .count();
    if params.search == SearchMode::Paper && failures > 0 {
        out.push(Hint::Search {
            search: SearchMode::Best,
            because: format!(
                "the paper search keeps the first verifying skill of each edge and follows one \
                 random successor; {failures} of its {} legs failed, and best-first search \
                 tries every candidate skill and self-loop prefix, most probable first",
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
    if let Some(h) = failed.and_then(|f| resolution(params, attempts, f)) {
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
