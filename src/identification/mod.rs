//! IDIM-LS (paper section III, eq. 4-10): offline identification from recorded positions and
//! torques, with filtering, parallel decimation, least squares by QR, standard deviations,
//! relative error, IDIM-WLS and cross-validation.

pub mod config;
mod log;
mod ls;
mod observation;

pub(crate) use config::check_min_velocity;
pub use config::{Derivatives, Estimation, IdentifyConfig, IdentifyOptions, Processing, SigmaEstimate, Weighting};
pub use log::{check_time, Log};
pub use ls::{solve, solve_reduced, LsSolution};
use crate::linalg::condition_number;
pub use observation::{build_observation, joint_states, Observation};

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
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct JointFit {
    pub joint: usize,
    pub relative_error_pct: f64,
    pub rms: f64,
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
}

fn fit_of(obs: &Observation, values: &[f64], n: usize, condition_number: f64) -> Fit {
    let est = &obs.w * DVector::from_column_slice(values);
    let e = &obs.y - &est;
    let rows = obs.used_rows();
    let mean = e.sum() / rows as f64;
    let per_joint = (0..n)
        .map(|j| {
            let idx = obs.joint_rows(j);
            let en: f64 = idx.clone().map(|r| e[r] * e[r]).sum::<f64>();
            let yn: f64 = idx.clone().map(|r| obs.y[r] * obs.y[r]).sum::<f64>();
            JointFit {
                joint: j + 1,
                relative_error_pct: if yn > 0.0 { 100.0 * (en / yn).sqrt() } else { 0.0 },
                rms: (en / idx.filter(|r| obs.used[*r]).count().max(1) as f64).sqrt(),
            }
        })
        .collect();
    Fit {
        relative_error_pct: 100.0 * e.norm() / obs.y.norm(),
        error_norm: e.norm(),
        residual_std: (e.iter().zip(&obs.used).filter(|(_, u)| **u).map(|(v, _)| (v - mean).powi(2)).sum::<f64>() / (rows - 1) as f64).sqrt(),
        condition_number,
        rows,
        per_joint,
    }
}

/// LS on the rows in use only (rows outside a velocity dead band), the residual given back
/// at every row (0 at the rows left out).
fn solve_used(w: &DMatrix<f64>, y: &DVector<f64>, used: &[bool], sigma: SigmaEstimate, rank_tol: f64) -> Result<LsSolution> {
    if used.iter().all(|u| *u) {
        return solve(w, y, sigma, rank_tol);
    }
    let rows: Vec<usize> = (0..used.len()).filter(|r| used[*r]).collect();
    let wu = w.select_rows(rows.iter());
    let yu = DVector::from_iterator(rows.len(), rows.iter().map(|r| y[*r]));
    let mut sol = solve(&wu, &yu, sigma, rank_tol)?;
    let mut residual = vec![0.0; used.len()];
    for (k, r) in rows.iter().enumerate() {
        residual[*r] = sol.residual[k];
    }
    sol.residual = residual;
    Ok(sol)
}

/// IDIM-LS (or IDIM-WLS) on a log.
pub fn identify(model: &Model, pm: &ParameterModel, log: &Log, opts: &IdentifyOptions) -> Result<Identification> {
    let obs = build_observation(model, pm, log, &opts.processing)?;
    let est = &opts.estimation;
    let mut solution = solve_used(&obs.w, &obs.y, &obs.used, est.sigma, est.rank_tol)?;
    if est.weighting == Weighting::Wls && model.dof() > 1 {
        // sigma_j^2 = ||e_j||^2 / (r_j - b r_j / r): the degrees of freedom shared by rows.
        let rows = obs.used_rows();
        let b = solution.rank as f64;
        let mut weights = vec![1.0; model.dof()];
        for (j, w) in weights.iter_mut().enumerate() {
            let idx = obs.joint_rows(j);
            let rj = idx.clone().filter(|r| obs.used[*r]).count() as f64;
            let ss: f64 = idx.map(|r| solution.residual[r].powi(2)).sum();
            let sj = (ss / (rj - b * rj / rows as f64).max(1.0)).sqrt();
            if sj > 0.0 {
                *w = 1.0 / sj;
            }
        }
        let mut ww = obs.w.clone();
        let mut yw = obs.y.clone();
        for r in 0..rows {
            let g = weights[obs.joint[r]];
            ww.row_mut(r).scale_mut(g);
            yw[r] *= g;
        }
        solution = solve_used(&ww, &yw, &obs.used, est.sigma, est.rank_tol)?;
    }
    let fit = fit_of(&obs, &solution.values, model.dof(), solution.condition_number);
    let estimate = (&obs.w * DVector::from_column_slice(&solution.values)).iter().copied().collect();
    Ok(Identification { names: pm.names.clone(), solution, fit, observation: obs, estimate, weighting: est.weighting })
}

/// Cross-validation: the parameters applied to another log, processed the same way.
pub fn cross_validate(model: &Model, pm: &ParameterModel, values: &[f64], log: &Log, processing: &Processing) -> Result<Fit> {
    let obs = build_observation(model, pm, log, processing)?;
    if values.len() != pm.len() {
        return Err(Error::numerical("parameter count does not match the identification model"));
    }
    Ok(fit_of(&obs, values, model.dof(), condition_number(&obs.w)))
}

/// A whole IDIM-LS run from a config: the model, its parameterisation, the identification on
/// the estimation data and the cross-validation.
#[derive(Debug, Clone)]
pub struct IdentifyRun {
    pub model: Model,
    pub parameters: ParameterModel,
    /// The estimation data.
    pub data: std::path::PathBuf,
    pub identification: Identification,
    pub validation: Option<Fit>,
}

/// Run IDIM-LS as a config describes it.
pub fn run(cfg: &IdentifyConfig) -> Result<IdentifyRun> {
    let model = cfg.model.load()?;
    let data = cfg.data.clone().ok_or_else(|| Error::setting("data", "no estimation data: set `data` in the config or pass --data"))?;
    let n = model.dof();
    let logged = cfg.options.processing.derivatives == Derivatives::Logged;
    let pm = ParameterModel::with_spec(&model, &cfg.parameters, &cfg.base)?;
    let log = Log::read(&data, &cfg.columns, &cfg.gains, n, logged)?;
    let identification = identify(&model, &pm, &log, &cfg.options)?;
    let validation = match &cfg.validate {
        Some(v) => {
            let vlog = Log::read(v, &cfg.columns, &cfg.gains, n, logged)?;
            Some(cross_validate(&model, &pm, &identification.solution.values, &vlog, &cfg.options.processing)?)
        }
        None => None,
    };
    Ok(IdentifyRun { model, parameters: pm, data, identification, validation })
}
