//! The tube of a certificate: the initial box X0 at step 0, then every leg's recorded hulls
//! (physical vertices, padded by the certificate's ε in its scaled coordinates, by a rounding
//! margin only in `proven` mode: `ParamsDoc::set_padding`) in order, as
//! [`crate::certificate::Certificate::rollout_plan`] rebuilds them for the rollouts.

use super::{CertifiedTube, MonitorError};
use crate::certificate::Certificate;
use crate::reach::{BoxSet, Hull, PaddedHull, ReachSet};

/// The certified tube of a verified certificate recorded with its hulls (`record_hulls`).
pub fn tube_from_certificate(cert: &Certificate) -> Result<CertifiedTube, MonitorError> {
    if !cert.verified {
        return Err(MonitorError::NotCertified {
            reason: "the document is a diagnosis (verified = false)".into(),
        });
    }
    let p = &cert.parameters;
    let init = BoxSet::new(cert.task.init_lower, cert.task.init_upper).map_err(|e| {
        MonitorError::NotCertified {
            reason: format!("task.init_lower/init_upper: {e}"),
        }
    })?;
    let mut legs = Vec::with_capacity(cert.strategy.len());
    for (k, leg) in cert.strategy.iter().enumerate() {
        let mut sets = Vec::with_capacity(leg.horizon);
        for (j, s) in leg.steps.iter().enumerate() {
            let field = format!("strategy[{k}].steps[{j}]");
            if s.step != j + 1 {
                return Err(MonitorError::NotCertified {
                    reason: format!("{field}.step is {}, expected {}", s.step, j + 1),
                });
            }
            if s.hull_vertices.is_empty() {
                return Err(MonitorError::NotCertified {
                    reason: format!(
                        "{field}.hull_vertices is empty: verify with record_hulls to monitor"
                    ),
                });
            }
            let z: Vec<[f64; 3]> = s
                .hull_vertices
                .iter()
                .map(|v| p.scaling.to_scaled(*v))
                .collect();
            let bad = |e| MonitorError::NotCertified {
                reason: format!("{field}.hull_vertices: {e}"),
            };
            let hull = Hull::of_points(&z).map_err(bad)?;
            sets.push(ReachSet::Padded(
                PaddedHull::new(hull, p.set_padding(), p.scaling).map_err(bad)?,
            ));
        }
        if sets.len() != leg.horizon {
            return Err(MonitorError::NotCertified {
                reason: format!(
                    "strategy[{k}] has {} recorded sets for horizon {}",
                    sets.len(),
                    leg.horizon
                ),
            });
        }
        legs.push(sets);
    }
    CertifiedTube::from_legs(Some(ReachSet::Box(init)), legs, p.scaling)
}
