//! The results of an IDIM-LS run as JSON: what `idim identify --json` writes and the Python
//! package's `Result.to_dict()` returns.

use super::{Fit, Identification, IdentifyRun};
use serde_json::json;

/// A number, or null where it is infinite (JSON has no infinity).
fn finite_or_null(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

pub fn fit_json(f: &Fit) -> serde_json::Value {
    json!({
        "relative_error_pct": f.relative_error_pct, "condition_number": f.condition_number,
        "error_norm": f.error_norm, "residual_std": f.residual_std, "rows": f.rows, "per_joint": f.per_joint,
    })
}

/// Each parameter: value, σ, %σ (null where not excited) and its regrouping `terms`.
fn parameters_json(run: &IdentifyRun, values: &[f64], std: &[f64]) -> Vec<serde_json::Value> {
    let (pm, id) = (&run.parameters, &run.identification);
    let terms = pm.terms(&run.model);
    let terms_json = |i: usize| terms[i].iter().map(|(c, n)| json!({"coefficient": c, "name": n})).collect::<Vec<_>>();
    (0..pm.len())
        .map(|i| {
            if id.solution.excited[i] {
                let pct = (values[i] != 0.0).then(|| 100.0 * std[i] / values[i].abs());
                json!({"name": id.names[i], "value": values[i], "std": std[i], "std_pct": pct, "excited": true, "terms": terms_json(i)})
            } else {
                json!({"name": id.names[i], "value": null, "std": null, "std_pct": null, "excited": false, "terms": terms_json(i)})
            }
        })
        .collect()
}

/// IDIM-IV's or DIDIM's iterations.
fn refinement_json(id: &Identification) -> Option<serde_json::Value> {
    id.refined.as_ref().map(|r| {
        json!({
            "method": r.method.name(),
            "converged": r.converged,
            "iterations": r.steps.len(),
            "simulations": r.simulations,
            "projected_simulations": r.projected,
            "seconds": r.seconds,
            "steps": r.steps,
            "start": id.names.iter().zip(&r.start).map(|(n, v)| json!({"name": n, "value": v})).collect::<Vec<_>>(),
        })
    })
}

/// Per experiment: the settings and why, the band, the noise floors, the stamps' jitter.
fn settings_json(id: &Identification) -> Vec<serde_json::Value> {
    id.observation
        .experiments
        .iter()
        .map(|x| {
            json!({
                "experiment": x.name, "choices": x.settled.choices, "excitation_hz": x.settled.excitation_hz,
                "noise_limited_hz": finite_or_null(x.settled.noise_limited_hz),
                "spectra": x.settled.spectra.iter().enumerate().map(|(j, s)| json!({"joint": j + 1, "noise_rms": s.noise_rms, "floor_psd": s.floor_psd, "band_hz": s.band_hz, "noise_limited_hz": finite_or_null(s.noise_limited_hz), "resolution_hz": s.resolution_hz})).collect::<Vec<_>>(),
                "jitter": x.jitter,
            })
        })
        .collect()
}

/// The consistent solve's report: the standard parameters, the fits, the prior's weight.
fn consistent_json(run: &IdentifyRun) -> Option<serde_json::Value> {
    run.identification.consistent.as_ref().map(|c| {
        json!({
            "standard": run.model.standard_names().iter().zip(&c.standard).map(|(n, v)| json!({"name": n, "value": v})).collect::<Vec<_>>(),
            "relative_error_pct": c.relative_error_pct,
            "unconstrained_error_pct": c.unconstrained_error_pct,
            "best_consistent_error_pct": c.best_consistent_error_pct,
            "prior_weight": c.prior_weight,
            "weight_reason": c.weight_reason,
            "bodies": c.bodies,
            "drive_divergence": c.drive_divergence,
            "undetermined": c.undetermined,
            "active_bounds": c.active_bounds,
            "notes": c.notes,
        })
    })
}

/// Every figure of a run: the estimate's name (`estimate`: "ls", "lmi", "iv", "didim",
/// "iv-lmi", "didim-lmi"; with the iterations under `refinement`) and its parameters
/// (value, sigma, %sigma, terms), the least squares' too when the consistent set is the
/// estimate, fit, settings chosen, warnings, validation and the consistent solve's report.
pub fn run_json(run: &IdentifyRun) -> serde_json::Value {
    let (pm, id) = (&run.parameters, &run.identification);
    let s = &id.solution;
    let not_excited: Vec<&str> = (0..pm.len()).filter(|&i| !s.excited[i]).map(|i| id.names[i].as_str()).collect();
    json!({
        "data": run.experiments.iter().map(|e| e.display()).collect::<Vec<_>>().join(", "),
        "experiments": run.experiments.iter().map(|e| e.name.clone()).collect::<Vec<_>>(),
        "estimate": id.estimate_name(),
        "parameters": parameters_json(run, id.values(), &id.std()),
        "unconstrained_parameters": id.consistent.as_ref().filter(|_| id.refined.is_none()).map(|_| parameters_json(run, &s.values, &s.std)),
        "refinement": refinement_json(id),
        "relative_error_pct": id.fit.relative_error_pct,
        "condition_number": s.condition_number,
        "error_norm": id.fit.error_norm,
        "residual_std": id.fit.residual_std,
        "sigma_rho": s.sigma_rho,
        "rows": id.fit.rows,
        "rank": s.rank,
        "not_excited": not_excited,
        "confounded": s.confounded.iter().map(|(d, with)| json!({"name": id.names[*d], "with": with.iter().map(|(k, c)| json!({"name": id.names[*k], "coefficient": c})).collect::<Vec<_>>()})).collect::<Vec<_>>(),
        "per_joint": id.fit.per_joint,
        "per_experiment": id.fit.per_experiment,
        "settings": settings_json(id),
        "selection": id.selection,
        "torque_delay_s": id.delay.as_ref().map(|d| d.delay_s),
        "delay_scan": id.delay.as_ref().map(|d| &d.scan),
        "warnings": id.warnings,
        "regrouping": pm.rigid.expressions,
        "weighting": format!("{:?}", id.weighting).to_lowercase(),
        "validation": run.validation.as_ref().map(fit_json),
        "consistent": consistent_json(run),
        "unconstrained_fit": id.unconstrained_fit.as_ref().map(fit_json),
    })
}
