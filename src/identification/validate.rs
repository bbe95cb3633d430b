//! Cross-validation (paper section IV): parameters applied to other experiments, processed as
//! the estimation's were.

use super::config::{Estimation, Processing, TorqueDelay};
use super::fit::{fit_of, Fit};
use super::log::Log;
use super::observe::{check_torque, observe};
use super::{delay, factored, Identification, ObservationMatrix};
use crate::error::{Error, Result};
use crate::linalg::condition_number;
use crate::model::Model;
use crate::parameters::ParameterModel;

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


/// The processing of the validation experiments: the config's settings, those it leaves out
/// derived from each validation log itself by the rules (its own noise floor and band: an
/// estimation log quantised finely and a validation log with white noise need different
/// cut-offs), and the estimation's delay.
pub(super) fn validation_processing(configured: &Processing, identification: &Identification) -> Processing {
    let mut processing = configured.clone();
    processing.select = false;
    processing.torque_delay = identification.delay.as_ref().map(|d| TorqueDelay::Seconds(d.delay_s));
    processing
}
