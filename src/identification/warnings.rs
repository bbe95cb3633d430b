//! What may bias a result, said beside it: the cut-off and decimation (backed by the
//! selection's scores), the torque delay's scan, weakly excited parameters, the condition
//! number, an iteration the budget stopped.

use super::config::{Estimation, Processing};
use super::delay::DelayScan;
use super::ls::LsSolution;
use super::{refine, select, settle, Observation};

/// The observation's warnings: each experiment's, the settings', the delay scan's.
pub(super) fn of_observation(obs: &Observation, p: &Processing, selection: Option<&select::Selection>, delay: Option<&DelayScan>) -> Vec<String> {
    let mut warnings: Vec<String> = obs.experiments.iter().flat_map(|x| x.warnings.clone()).collect();
    warnings.extend(settings_warnings(obs, p, selection));
    warnings.extend(delay.and_then(|d| d.note.clone()));
    warnings
}

/// The warnings about the cut-off and decimation: an audit's finding, or (settings no score
/// checked) the rules' concerns as they stand.
pub(super) fn settings_warnings(obs: &Observation, p: &Processing, selection: Option<&select::Selection>) -> Vec<String> {
    match selection {
        Some(s) => s.warning.iter().map(|w| format!("{}: {w} (the concerns: {})", obs.experiments.iter().map(|x| x.name.as_str()).collect::<Vec<_>>().join(", "), obs.experiments.iter().flat_map(|x| settle::concerns(p, &x.settled)).collect::<Vec<_>>().join("; "))).collect(),
        None => obs.experiments.iter().flat_map(|x| settle::concerns(p, &x.settled).into_iter().map(move |c| format!("{}: {c} (not checked against other settings: processing.select = false, logged derivatives, or W above its memory budget)", x.name))).collect(),
    }
}

/// The estimate's warnings: parameters with a large `%sigma`, a large condition number.
pub(super) fn estimate_warnings(names: &[String], s: &LsSolution, est: &Estimation) -> Vec<String> {
    let mut out = Vec::new();
    let weak: Vec<String> = (0..names.len()).filter_map(|i| s.std_pct(i).filter(|p| *p > est.std_pct_bound).map(|p| format!("{} ({p:.0} %)", names[i]))).collect();
    if !weak.is_empty() {
        out.push(format!("{} parameters with %σ above {}: {} (the trajectory excites them weakly; their values are uncertain)", weak.len(), est.std_pct_bound, weak.join(", ")));
    }
    if s.condition_number > est.condition_bound {
        out.push(format!("condition number {:.3e} above {:.0e}: the observation matrix is badly conditioned (a more exciting trajectory would help)", s.condition_number, est.condition_bound));
    }
    out
}


/// An iteration the budget stopped is said to be so.
pub(super) fn refine_warnings(r: &refine::Refined) -> Vec<String> {
    if r.converged {
        return Vec::new();
    }
    let last = r.steps.last().expect("one step");
    vec![format!(
        "{} stopped after {} iterations without converging (last parameter change {:.3e}): the iteration budget (estimation.iterations) decided this estimate, not the data",
        r.method.name(),
        r.steps.len(),
        last.parameter_change
    )]
}
