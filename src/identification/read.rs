//! The read stage: a config's experiments read into checked, joint-side [`Log`]s.

use super::config::{Derivatives, IdentifyConfig};
use super::experiment::{DataSide, Experiment};
use super::log::{Log, LogSpec};
use crate::error::{Error, Result};
use crate::model::Model;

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
