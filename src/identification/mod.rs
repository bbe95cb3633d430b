//! IDIM-LS (paper section III, eq. 4-10): offline identification from recorded positions and
//! torques, with filtering, parallel decimation, least squares by QR, standard deviations,
//! relative error, IDIM-WLS and cross-validation.

pub mod config;
mod log;
mod delay;
mod ls;
pub mod json;
pub mod model_out;
mod observation;
mod states;
mod factored;
pub mod settle;
pub mod select;
pub mod refine;

pub(crate) use config::check_min_velocity;
pub use config::{AutoDelay, DeadBand, DeadBandStage, Derivatives, Estimation, IdentifyConfig, IdentifyOptions, Processing, SigmaEstimate, TorqueDelay, Weighting, MAX_THREADS, OBSERVATION_MEMORY_MIB, SERIES_MEMORY_MIB};
pub use log::{check_time, display_name, DataSide, Experiment, Log, LogSpec};
pub use ls::{solve, solve_blocks, solve_blocks_factored, solve_from_factor, solve_reduced, LsSolution};
use crate::consistency::{prior_of, ConsistencyMode, ConsistentSolution};
use crate::linalg::condition_number;
pub use observation::{build_observation, estimate_in_blocks, ExperimentRows, Observation, TorqueSampler};
pub use factored::{FactoredBlock, ObservationMatrix};
pub use states::joint_states;
pub use delay::DelayScan;
pub use json::run_json;
pub use settle::Choice;

use crate::error::{Error, Result};
use crate::model::Model;
use crate::parameters::ParameterModel;
use nalgebra::{DMatrix, DVector};

/// Fit statistics of parameters on one data set.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Fit {
    /// `100 ||Y - W chi|| / ||Y||`.
    pub relative_error_pct: f64,
    pub error_norm: f64,
    /// Sample standard deviation of the residual.
    pub residual_std: f64,
    pub condition_number: f64,
    pub rows: usize,
    /// Per joint: relative error (%) and RMS residual.
    pub per_joint: Vec<JointFit>,
    /// Per experiment: relative error (%).
    pub per_experiment: Vec<ExperimentFit>,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct JointFit {
    pub joint: usize,
    pub relative_error_pct: f64,
    pub rms: f64,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct ExperimentFit {
    pub name: String,
    pub relative_error_pct: f64,
    pub rows: usize,
}

/// Result of IDIM-LS on one data set.
#[derive(Debug, Clone)]
pub struct Identification {
    pub names: Vec<String>,
    pub solution: LsSolution,
    pub fit: Fit,
    pub observation: Observation,
    /// Estimated `W chi` on the decimated rows (for plots).
    pub estimate: Vec<f64>,
    pub weighting: Weighting,
    /// The `%sigma` above which a parameter is warned about (`estimation.std_pct_bound`).
    pub std_pct_bound: f64,
    /// The torque delay used and, when estimated, the scan.
    pub delay: Option<DelayScan>,
    /// What may bias the result: per experiment, then the estimate's.
    pub warnings: Vec<String>,
    /// The physically consistent estimate (`[estimation] consistency = "lmi"`): then `fit` and
    /// `estimate` are its own, and `unconstrained_fit` the least squares'.
    pub consistent: Option<ConsistentSolution>,
    pub unconstrained_fit: Option<Fit>,
    /// How the derived cut-off and decimation were chosen among candidates (none when the
    /// config gives them, or `processing.select = false`).
    pub selection: Option<select::Selection>,
    /// IDIM-IV or DIDIM (`[estimation] method`): then `solution` holds its values and
    /// standard deviations, and this the iterations, from the IDIM-LS start.
    pub refined: Option<refine::Refined>,
}

impl Identification {
    /// The estimate a user takes away: the consistent one when asked for, else the LS values.
    pub fn values(&self) -> &[f64] {
        self.consistent.as_ref().map_or(&self.solution.values, |c| &c.values)
    }

    /// The standard deviations of [`values`](Self::values): IDIM-LS's (paper eq. 9), or the
    /// consistent estimate's local covariance scaled by the same `sigma_rho`.
    pub fn std(&self) -> Vec<f64> {
        match &self.consistent {
            Some(c) => c.std_per_sigma.iter().zip(&self.solution.excited).map(|(s, e)| if *e { self.solution.sigma_rho * s } else { 0.0 }).collect(),
            None => self.solution.std.clone(),
        }
    }

    /// Which set [`values`](Self::values) holds: `"lmi"` (the physically consistent one) or
    /// `"ls"` (IDIM-LS, weighted or not).
    /// With IDIM-IV or DIDIM: `"iv"`, `"didim"`, `"iv-lmi"`, `"didim-lmi"`.
    pub fn estimate_name(&self) -> String {
        match (&self.refined, &self.consistent) {
            (Some(r), c) => refine::estimate_name(r.method, if c.is_some() { ConsistencyMode::Lmi } else { ConsistencyMode::None }),
            (None, Some(_)) => "lmi".into(),
            (None, None) => "ls".into(),
        }
    }
}

/// `100 sqrt(sum e^2 / sum y^2)` over `rows`: 0 when both are zero there, NaN (undefined,
/// printed as such) when only `y` is.
fn relative_pct(e: &DVector<f64>, y: &DVector<f64>, rows: impl Iterator<Item = usize>) -> f64 {
    let (mut en, mut yn) = (0.0, 0.0);
    for r in rows {
        en += e[r] * e[r];
        yn += y[r] * y[r];
    }
    pct_of(en, yn)
}

fn fit_of(obs: &Observation, values: &[f64], n: usize, condition_number: f64) -> Fit {
    let ObservationMatrix::Dense(w) = &obs.w else { return fit_of_factors(obs, values, n, condition_number) };
    let est = w * DVector::from_column_slice(values);
    let e = &obs.y - &est;
    let rows = obs.used_rows();
    let mean = e.sum() / rows as f64;
    let per_joint = (0..n)
        .map(|j| {
            let en: f64 = obs.joint_rows(j).map(|r| e[r] * e[r]).sum::<f64>();
            let used = obs.joint_rows(j).filter(|r| obs.used[*r]).count();
            JointFit { joint: j + 1, relative_error_pct: relative_pct(&e, &obs.y, obs.joint_rows(j)), rms: (en / used.max(1) as f64).sqrt() }
        })
        .collect();
    let per_experiment = (0..obs.experiments.len())
        .map(|x| {
            let r = obs.experiment_rows(x);
            ExperimentFit { name: obs.experiments[x].name.clone(), relative_error_pct: relative_pct(&e, &obs.y, r.clone()), rows: r.filter(|r| obs.used[*r]).count() }
        })
        .collect();
    Fit {
        relative_error_pct: 100.0 * e.norm() / obs.y.norm(),
        error_norm: e.norm(),
        residual_std: (e.iter().zip(&obs.used).filter(|(_, u)| **u).map(|(v, _)| (v - mean).powi(2)).sum::<f64>() / (rows - 1) as f64).sqrt(),
        condition_number,
        rows,
        per_joint,
        per_experiment,
    }
}

/// `100 sqrt(en / yn)`: 0 when both are zero, NaN when only `yn` is.
fn pct_of(en: f64, yn: f64) -> f64 {
    if yn > 0.0 {
        100.0 * (en / yn).sqrt()
    } else if en == 0.0 {
        0.0
    } else {
        f64::NAN
    }
}

/// [`fit_of`] of a factored observation: each block's residual from its factor.
fn fit_of_factors(obs: &Observation, values: &[f64], n: usize, condition_number: f64) -> Fit {
    let ObservationMatrix::Factored { blocks, .. } = &obs.w else { unreachable!("a factored observation") };
    let yy = |r: std::ops::Range<usize>| obs.y.rows(r.start, r.len()).norm_squared();
    // Per experiment and joint (block e n + j, the order of `row_blocks`): the residual's
    // square norm, y's, the residual's sum, the rows used.
    let all: Vec<Vec<(f64, f64, f64, usize)>> = (0..obs.experiments.len())
        .map(|e| {
            (0..n)
                .map(|j| {
                    let b = &blocks[e * n + j];
                    assert_eq!(b.rows, obs.rows_of(e, j), "factored blocks in row order");
                    (b.residual_sq(values), yy(b.rows.clone()), b.residual_sum(values), b.used)
                })
                .collect()
        })
        .collect();
    let per_joint = (0..n)
        .map(|j| {
            let (en, yn, used) = all.iter().fold((0.0, 0.0, 0), |(a, b, u), x| (a + x[j].0, b + x[j].1, u + x[j].3));
            JointFit { joint: j + 1, relative_error_pct: pct_of(en, yn), rms: (en / used.max(1) as f64).sqrt() }
        })
        .collect();
    let per_experiment = all
        .iter()
        .enumerate()
        .map(|(e, x)| {
            let (en, yn, used) = x.iter().fold((0.0, 0.0, 0), |(a, b, u), s| (a + s.0, b + s.1, u + s.3));
            ExperimentFit { name: obs.experiments[e].name.clone(), relative_error_pct: pct_of(en, yn), rows: used }
        })
        .collect();
    let rows = obs.used_rows();
    let (en, sum) = all.iter().flatten().fold((0.0, 0.0), |(a, b), s| (a + s.0, b + s.2));
    let mean = sum / rows as f64;
    Fit {
        relative_error_pct: 100.0 * en.sqrt() / obs.y.norm(),
        error_norm: en.sqrt(),
        residual_std: ((en - rows as f64 * mean * mean).max(0.0) / (rows - 1) as f64).sqrt(),
        condition_number,
        rows,
        per_joint,
        per_experiment,
    }
}

/// LS on the rows in use (rows in a velocity dead band are zero and not counted), factored
/// by blocks of rows, each joint's rows scaled by `weights` (IDIM-WLS); with the triangular
/// factor of `[W | Y]`.
fn solve_used(obs: &Observation, weights: Option<&[f64]>, est: &Estimation) -> Result<(LsSolution, DMatrix<f64>)> {
    match (&obs.w, weights) {
        (ObservationMatrix::Dense(w), None) => solve_blocks_factored(w, &obs.y, &obs.row_blocks(), &obs.used, est.sigma, est.rank_tol),
        (ObservationMatrix::Dense(w), Some(weights)) => {
            let mut ww = w.clone();
            let mut yw = obs.y.clone();
            for r in 0..obs.y.len() {
                let g = weights[obs.joint[r]];
                ww.row_mut(r).scale_mut(g);
                yw[r] *= g;
            }
            solve_blocks_factored(&ww, &yw, &obs.row_blocks(), &obs.used, est.sigma, est.rank_tol)
        }
        (ObservationMatrix::Factored { cols, blocks }, weights) => {
            let scaled: Vec<FactoredBlock> = match weights {
                Some(g) => blocks.iter().map(|b| b.scaled(g[obs.joint[b.rows.start]])).collect(),
                None => blocks.clone(),
            };
            let (r_aug, sums) = factored::stacked(&scaled, *cols);
            let s = solve_from_factor(&r_aug, &sums, obs.used_rows(), est.sigma, est.rank_tol)?;
            Ok((s, r_aug))
        }
    }
}

/// The warnings about the cut-off and decimation: an audit's finding, or (settings no score
/// checked) the rules' concerns as they stand.
fn settings_warnings(obs: &Observation, p: &Processing, selection: Option<&select::Selection>) -> Vec<String> {
    match selection {
        Some(s) => s.warning.iter().map(|w| format!("{}: {w} (the concerns: {})", obs.experiments.iter().map(|x| x.name.as_str()).collect::<Vec<_>>().join(", "), obs.experiments.iter().flat_map(|x| settle::concerns(p, &x.settled)).collect::<Vec<_>>().join("; "))).collect(),
        None => obs.experiments.iter().flat_map(|x| settle::concerns(p, &x.settled).into_iter().map(move |c| format!("{}: {c} (not checked against other settings: processing.select = false, logged derivatives, or W above its memory budget)", x.name))).collect(),
    }
}

/// The estimate's warnings: parameters with a large `%sigma`, a large condition number.
fn estimate_warnings(names: &[String], s: &LsSolution, est: &Estimation) -> Vec<String> {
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

/// IDIM-WLS weights: `1 / sigma_j` per joint from a first pass's residual, with
/// `sigma_j^2 = ||e_j||^2 / (r_j - b r_j / r)` (the degrees of freedom shared by rows).
fn wls_weights(obs: &Observation, first: &LsSolution, n: usize) -> Vec<f64> {
    let rows = obs.used_rows() as f64;
    let b = first.rank as f64;
    (0..n)
        .map(|j| {
            let rj = obs.joint_rows(j).filter(|r| obs.used[*r]).count() as f64;
            let ss: f64 = match &obs.w {
                ObservationMatrix::Dense(_) => obs.joint_rows(j).map(|r| first.residual[r].powi(2)).sum(),
                ObservationMatrix::Factored { blocks, .. } => blocks.iter().filter(|x| obs.joint[x.rows.start] == j).map(|x| x.residual_sq(&first.values)).sum(),
            };
            let sj = (ss / (rj - b * rj / rows).max(1.0)).sqrt();
            if sj > 0.0 { 1.0 / sj } else { 1.0 }
        })
        .collect()
}

/// IDIM-LS (or IDIM-WLS) on a log.
pub fn identify(model: &Model, pm: &ParameterModel, log: &Log, opts: &IdentifyOptions) -> Result<Identification> {
    identify_experiments(model, pm, std::slice::from_ref(log), opts)
}

/// IDIM-LS (or IDIM-WLS) on several experiments: each filtered, differentiated and
/// decimated on its own, their rows stacked; derived settings chosen on held-back spans.
pub fn identify_experiments(model: &Model, pm: &ParameterModel, logs: &[Log], opts: &IdentifyOptions) -> Result<Identification> {
    identify_validated(model, pm, logs, &[], opts)
}

/// [`identify_experiments`] with the derived settings chosen by how well they predict the
/// `validation` experiments (held-back spans of the estimation ones when empty).
pub fn identify_validated(model: &Model, pm: &ParameterModel, logs: &[Log], validation: &[Log], opts: &IdentifyOptions) -> Result<Identification> {
    let (obs, delay, selection) = observe_aligned(model, pm, logs, validation, opts)?;
    let est = &opts.estimation;
    let (mut solution, mut factor) = solve_used(&obs, None, est)?;
    let mut weights = None;
    if est.weighting == Weighting::Wls && model.dof() > 1 {
        let g = wls_weights(&obs, &solution, model.dof());
        (solution, factor) = solve_used(&obs, Some(&g), est)?;
        weights = Some(g);
    }
    let mut fit = fit_of(&obs, &solution.values, model.dof(), solution.condition_number);
    let mut warnings: Vec<String> = obs.experiments.iter().flat_map(|x| x.warnings.clone()).collect();
    warnings.extend(settings_warnings(&obs, &opts.processing, selection.as_ref()));
    warnings.extend(delay.as_ref().and_then(|d| d.note.clone()));
    warnings.extend(estimate_warnings(&pm.names, &solution, est));
    let (mut consistent, mut unconstrained_fit) = (None, None);
    let refined = refine_stage(model, pm, logs, &obs, &mut solution, weights.as_deref(), opts)?;
    if let Some(r) = &refined {
        warnings.extend(refine_warnings(r));
        if let Some(c) = &r.update.consistent {
            // Every update was projected: the last projection is the consistent estimate.
            warnings.extend(c.warnings.iter().cloned());
            unconstrained_fit = Some(fit.clone());
            consistent = Some(c.clone());
        }
        fit = fit_of(&obs, &solution.values, model.dof(), solution.condition_number);
    } else if est.consistency == ConsistencyMode::Lmi {
        let c = crate::consistency::solve(model, pm, &factor, &solution.values, &prior_of(model, pm), &opts.consistency)?;
        warnings.extend(c.warnings.iter().cloned());
        unconstrained_fit = Some(std::mem::replace(&mut fit, fit_of(&obs, &c.values, model.dof(), solution.condition_number)));
        consistent = Some(c);
    }
    let values = consistent.as_ref().map_or(&solution.values, |c| &c.values).clone();
    let estimate = match &obs.w {
        ObservationMatrix::Dense(w) => (w * DVector::from_column_slice(&values)).iter().copied().collect(),
        ObservationMatrix::Factored { .. } => {
            // W is not held: W chi by one more pass over each log, the LS residual with it.
            let mut sets = estimates_in_blocks(model, pm, logs, &opts.processing, &obs, &[&solution.values, &values])?;
            let estimate = sets.pop().expect("two estimates");
            // The residual of the system solved: each joint's rows weighted with IDIM-WLS.
            let g = |r: usize| weights.as_ref().map_or(1.0, |g| g[obs.joint[r]]);
            solution.residual = obs.y.iter().zip(&sets[0]).enumerate().map(|(r, (y, e))| g(r) * y - g(r) * e).collect();
            estimate
        }
    };
    Ok(Identification { names: pm.names.clone(), solution, fit, observation: obs, estimate, weighting: est.weighting, std_pct_bound: est.std_pct_bound, delay, warnings, consistent, unconstrained_fit, selection, refined })
}

/// IDIM-IV or DIDIM from the IDIM-LS `solution` (or the model's values), when the config asks
/// for one: `solution` then holds its values, standard deviations and residual.
fn refine_stage(model: &Model, pm: &ParameterModel, logs: &[Log], obs: &Observation, solution: &mut LsSolution, weights: Option<&[f64]>, opts: &IdentifyOptions) -> Result<Option<refine::Refined>> {
    let r = &opts.refinement;
    if r.method == refine::Method::Ls {
        return Ok(None);
    }
    let spec = opts.closed_loop.as_ref().ok_or_else(|| Error::setting("estimation.method", "IDIM-IV and DIDIM need a [closed_loop] table"))?;
    let closed_loop = crate::simulation::ClosedLoop::new(spec, model)?;
    let weights = weights.map_or_else(|| if model.dof() > 1 { wls_weights(obs, solution, model.dof()) } else { vec![1.0] }, |w| w.to_vec());
    let prior = prior_of(model, pm);
    let t_start: Vec<f64> = logs.iter().map(|l| l.t[0]).collect();
    let inputs = refine::LoopInputs {
        model,
        pm,
        closed_loop: &closed_loop,
        t_start: &t_start,
        weights: &weights,
        excited: &solution.excited,
        consistency: (opts.estimation.consistency == ConsistencyMode::Lmi).then_some(&opts.consistency),
        prior: &prior,
        logs,
        processing: &opts.processing,
        estimation: &opts.estimation,
    };
    let start = match r.start {
        refine::Start::Ls => solution.values.clone(),
        refine::Start::Model => pm.values_of(model),
    };
    let refined = refine::refine(obs, &inputs, r, &start)?;
    solution.values = refined.update.values.clone();
    solution.std = refined.update.std.clone();
    solution.sigma_rho = refined.update.sigma;
    if let ObservationMatrix::Dense(w) = &obs.w {
        solution.residual = (&obs.y - w * DVector::from_column_slice(&solution.values)).iter().copied().collect();
    }
    Ok(Some(refined))
}

/// An iteration the budget stopped is said to be so.
fn refine_warnings(r: &refine::Refined) -> Vec<String> {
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

/// Whether the rules doubt a cut-off or decimation the config gives, on some experiment.
fn has_concerns(pm: &ParameterModel, logs: &[Log], p: &Processing) -> Result<bool> {
    for l in logs {
        if !settle::concerns(p, &settle::settle(p, l, pm.has_coulomb(), pm.len())?).is_empty() {
            return Ok(true);
        }
    }
    Ok(false)
}

/// The observation of the experiments with its torque delay applied: under the chosen
/// candidate's processing when settings are left to derive, else as configured.
fn observe_aligned(model: &Model, pm: &ParameterModel, logs: &[Log], validation: &[Log], opts: &IdentifyOptions) -> Result<(Observation, Option<DelayScan>, Option<select::Selection>)> {
    if logs.is_empty() {
        return Err(Error::setting("data", "no experiment to identify from"));
    }
    let p = &opts.processing;
    let incumbent = if select::applies(p) {
        Some(select::Incumbent::Rules)
    } else if p.select && p.derivatives != Derivatives::Logged && has_concerns(pm, logs, p)? {
        // Settings the config gives that the rules doubt: audited by the same scores.
        Some(select::Incumbent::Config)
    } else {
        None
    };
    if let Some(incumbent) = incumbent {
        if let Some((obs, delay, selection)) = select::select(model, pm, logs, validation, opts, incumbent)? {
            check_torque(&obs)?;
            return Ok((obs, delay, Some(selection)));
        }
    }
    let mut obs = observe(model, pm, logs, &opts.processing)?;
    check_torque(&obs)?;
    let shortest = logs.iter().map(|l| l.t[l.len() - 1] - l.t[0]).fold(f64::INFINITY, f64::min);
    let delay = delay::align(&mut obs, &opts.processing, &opts.estimation, shortest)?;
    Ok((obs, delay, None))
}

/// `W chi` of each of `values` on every row of a stacked observation, by a pass over each
/// experiment's log ([`estimate_in_blocks`]).
fn estimates_in_blocks(model: &Model, pm: &ParameterModel, logs: &[Log], p: &Processing, obs: &Observation, values: &[&[f64]]) -> Result<Vec<Vec<f64>>> {
    let mut out = vec![Vec::with_capacity(obs.y.len()); values.len()];
    for (e, (log, x)) in logs.iter().zip(&obs.experiments).enumerate() {
        let rows = obs.experiment_rows(e);
        for (o, part) in out.iter_mut().zip(estimate_in_blocks(model, pm, log, p, x, &obs.used[rows], values)?) {
            o.extend(part);
        }
    }
    Ok(out)
}

/// A zero torque on every row used leaves the relative error undefined (and nothing to fit).
fn check_torque(obs: &Observation) -> Result<()> {
    if obs.y.norm() == 0.0 {
        let names: Vec<&str> = obs.experiments.iter().map(|x| x.name.as_str()).collect();
        return Err(Error::data(names.join(", "), "the torque is zero on every row used: there is nothing to identify and the relative error is undefined"));
    }
    Ok(())
}

/// The stacked observation of several logs (each with its own name).
fn observe(model: &Model, pm: &ParameterModel, logs: &[Log], processing: &Processing) -> Result<Observation> {
    if logs.is_empty() {
        return Err(Error::setting("data", "no experiment to identify from"));
    }
    let mut parts = logs.iter().map(|l| build_observation(model, pm, l, processing)).collect::<Result<Vec<_>>>()?;
    if parts.iter().any(|o| o.w.dense().is_none()) {
        // The held parts are factored into the stack: their Y must carry the delay first
        // (a factored part's does already; "auto" was refused when it was built).
        if let Some(TorqueDelay::Seconds(d)) = processing.torque_delay {
            for o in parts.iter_mut().filter(|o| o.w.dense().is_some()) {
                delay::delay_y(o, d);
            }
        }
    }
    Ok(Observation::stack(parts))
}

/// Cross-validation: the parameters applied to another log, processed the same way.
pub fn cross_validate(model: &Model, pm: &ParameterModel, values: &[f64], log: &Log, processing: &Processing) -> Result<Fit> {
    cross_validate_experiments(model, pm, values, std::slice::from_ref(log), processing)
}

/// Cross-validation on several experiments, each processed on its own.
pub fn cross_validate_experiments(model: &Model, pm: &ParameterModel, values: &[f64], logs: &[Log], processing: &Processing) -> Result<Fit> {
    if values.len() != pm.len() {
        return Err(Error::numerical("parameter count does not match the identification model"));
    }
    let mut obs = observe(model, pm, logs, processing)?;
    if let Some(TorqueDelay::Auto(_)) = processing.torque_delay {
        return Err(Error::setting("processing.torque_delay", "cross-validation takes the delay of the estimation (an \"auto\" delay is estimated there)"));
    }
    let shortest = logs.iter().map(|l| l.t[l.len() - 1] - l.t[0]).fold(f64::INFINITY, f64::min);
    delay::align(&mut obs, processing, &Estimation::default(), shortest)?;
    check_torque(&obs)?;
    let cond = match &obs.w {
        ObservationMatrix::Dense(w) => condition_number(w),
        ObservationMatrix::Factored { cols, blocks } => condition_number(&factored::stacked(blocks, *cols).0.view((0, 0), (*cols, *cols)).into_owned()),
    };
    Ok(fit_of(&obs, values, model.dof(), cond))
}

/// A whole IDIM-LS run from a config: the model, its parameterisation, the identification on
/// the estimation experiments and the cross-validation.
#[derive(Debug, Clone)]
pub struct IdentifyRun {
    pub model: Model,
    pub parameters: ParameterModel,
    pub experiments: Vec<Experiment>,
    pub identification: Identification,
    pub validation: Option<Fit>,
}

/// Read the experiments of a config for `model`.
pub fn read_experiments(cfg: &IdentifyConfig, model: &Model, experiments: &[Experiment]) -> Result<Vec<Log>> {
    let motor_side = match cfg.data_side {
        DataSide::Joint => None,
        DataSide::Motor => Some(model.transmission().ok_or_else(|| Error::setting("transmission.data_side", "\"motor\" needs a transmission (in the model, or `ratio` in [transmission])"))?),
    };
    let p = &cfg.options.processing;
    let spec = LogSpec {
        columns: &cfg.columns,
        gains: &cfg.gains,
        n: model.dof(),
        velocities: p.derivatives != Derivatives::Filtered,
        accelerations: p.derivatives == Derivatives::Logged,
        motor_side,
        resample: p.resample,
    };
    experiments
        .iter()
        .map(|e| {
            let mut log = Log::read_experiment(e, &spec)?;
            log.source = e.name.clone();
            Ok(log)
        })
        .collect()
}

/// Run IDIM-LS as a config describes it.
pub fn run(cfg: &IdentifyConfig) -> Result<IdentifyRun> {
    let model = cfg.load_model()?;
    if cfg.data.is_empty() {
        return Err(Error::setting("data", "no estimation data: set `data` in the config or pass --data"));
    }
    let pm = ParameterModel::with_spec(&model, &cfg.parameters, &cfg.base)?;
    let logs = read_experiments(cfg, &model, &cfg.data)?;
    let vlogs = read_experiments(cfg, &model, &cfg.validate)?;
    let identification = identify_validated(&model, &pm, &logs, &vlogs, &cfg.options)?;
    let validation = if cfg.validate.is_empty() {
        None
    } else {
        // The validation data is processed by the same method as the estimation's: the
        // config's settings, and those it leaves out derived from each validation log itself
        // by the rules (its own noise floor and band: an estimation log quantised finely and a
        // validation log with white noise need different cut-offs); the estimation's delay.
        let mut processing = cfg.options.processing.clone();
        processing.select = false;
        processing.torque_delay = identification.delay.as_ref().map(|d| TorqueDelay::Seconds(d.delay_s));
        Some(cross_validate_experiments(&model, &pm, identification.values(), &vlogs, &processing)?)
    };
    Ok(IdentifyRun { model, parameters: pm, experiments: cfg.data.clone(), identification, validation })
}
