//! IDIM-LS (paper section III, eq. 4-10): offline identification from recorded positions and
//! torques, with filtering, parallel decimation, least squares by QR, standard deviations,
//! relative error, IDIM-WLS and cross-validation; IDIM-IV and DIDIM on closed-loop data.
//!
//! The identification is a pipeline; each stage is a module, the data between them types:
//! 1. [`read`]: the config's experiments → checked joint-side [`Log`]s;
//! 2. [`settle`]: each log's spectrum → the settings it leaves out, with their reasons
//!    ([`settle::Settled`]), and [`select`]: candidates around them scored on held-back data;
//! 3. [`observe`]: the logs under the chosen settings → the stacked [`Observation`] `W`, `Y`,
//!    aligned in time ([`delay`]);
//! 4. [`solve`]: IDIM-LS or IDIM-WLS by the blocked QR → [`LsSolution`] and its [`Fit`];
//! 5. [`refine`]: IDIM-IV or DIDIM from the LS start (`[estimation] method`);
//! 6. [`constrain`]: the physically consistent projection (`consistency = "lmi"`);
//! 7. [`predict`]: `W chi` on every row, for plots and the residual;
//! 8. [`validate`]: the estimate on the `[[validate]]` experiments;
//! then [`result`] ([`Identification`], [`IdentifyRun`]) and [`json`].

pub mod config;
mod experiment;
mod log;
mod read;
pub mod settle;
pub mod dead_band;
pub mod select;
mod observation;
mod states;
mod factored;
mod observe;
mod delay;
mod ls;
mod solve;
mod fit;
pub mod refine;
mod constrain;
mod predict;
mod validate;
mod warnings;
mod result;
pub mod json;
pub mod model_out;

pub(crate) use config::check_min_velocity;
pub use config::{AutoDelay, DeadBand, DeadBandStage, Derivatives, Estimation, IdentifyConfig, IdentifyOptions, Processing, SigmaEstimate, TorqueDelay, Weighting, MAX_THREADS, OBSERVATION_MEMORY_MIB, SERIES_MEMORY_MIB};
pub use experiment::{display_name, Columns, DataSide, Experiment, Gain, Gains};
pub use log::{check_time, Log, LogSpec};
pub use ls::{solve, solve_blocks, solve_blocks_factored, solve_from_factor, solve_reduced, LsSolution};
pub use observation::{build_observation, estimate_in_blocks, ExperimentRows, Observation, TorqueSampler};
pub use factored::{FactoredBlock, ObservationMatrix};
pub use states::joint_states;
pub use delay::DelayScan;
pub use fit::{ExperimentFit, Fit, JointFit};
pub use json::run_json;
pub use read::read_experiments;
pub use result::{Identification, IdentifyRun};
pub use settle::Choice;
pub use validate::{cross_validate, cross_validate_experiments};

use crate::error::{Error, Result};
use crate::model::Model;
use crate::parameters::ParameterModel;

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
/// `validation` experiments (held-back spans of the estimation ones when empty): the
/// pipeline's stages 2-7 in order.
pub fn identify_validated(model: &Model, pm: &ParameterModel, logs: &[Log], validation: &[Log], opts: &IdentifyOptions) -> Result<Identification> {
    let (obs, delay, selection) = observe::observe_aligned(model, pm, logs, validation, opts)?;
    let est = &opts.estimation;
    let solve::Solved { mut solution, factor, weights } = solve::solve(&obs, model.dof(), est)?;
    let ls_fit = fit::fit_of(&obs, &solution.values, model.dof(), solution.condition_number);
    let mut warnings = warnings::of_observation(&obs, &opts.processing, selection.as_ref(), delay.as_ref());
    warnings.extend(warnings::estimate_warnings(&pm.names, &solution, est));
    let refined = refine::stage::stage(model, pm, logs, &obs, &mut solution, weights.as_deref(), opts)?;
    let constrained = constrain::constrain(model, pm, &obs, &factor, &solution, ls_fit, refined.as_ref(), opts)?;
    warnings.extend(constrained.warnings);
    let values = constrained.consistent.as_ref().map_or(&solution.values, |c| &c.values).clone();
    let estimate = predict::predict(model, pm, logs, &opts.processing, &obs, &mut solution, &values, weights.as_deref())?;
    Ok(Identification {
        names: pm.names.clone(),
        solution,
        fit: constrained.fit,
        observation: obs,
        estimate,
        weighting: est.weighting,
        std_pct_bound: est.std_pct_bound,
        delay,
        warnings,
        consistent: constrained.consistent,
        unconstrained_fit: constrained.unconstrained_fit,
        selection,
        refined,
    })
}

/// Run an identification as a config describes it: stage 1 (read), the identification, then
/// stage 8 (validate).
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
        let processing = validate::validation_processing(&cfg.options.processing, &identification);
        Some(cross_validate_experiments(&model, &pm, identification.values(), &vlogs, &processing)?)
    };
    Ok(IdentifyRun { model, parameters: pm, experiments: cfg.data.clone(), identification, validation })
}
