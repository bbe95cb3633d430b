//! The predict stage: the estimate's torque `W chi` on every row of the observation (for the
//! plots), and for a factored observation, whose `W` is not held, the LS residual with it by
//! one more pass over each log.

use super::config::Processing;
use super::log::Log;
use super::ls::LsSolution;
use super::observe::estimates_in_blocks;
use super::{Observation, ObservationMatrix};
use crate::error::Result;
use crate::model::Model;
use crate::parameters::ParameterModel;
use nalgebra::DVector;

/// `W values` on every row; a factored observation's `solution.residual` filled in on the way
/// (each joint's rows weighted with IDIM-WLS's `weights`, as the system solved).
#[allow(clippy::too_many_arguments)]
pub(super) fn predict(model: &Model, pm: &ParameterModel, logs: &[Log], p: &Processing, obs: &Observation, solution: &mut LsSolution, values: &[f64], weights: Option<&[f64]>) -> Result<Vec<f64>> {
    match &obs.w {
        ObservationMatrix::Dense(w) => Ok((w * DVector::from_column_slice(values)).iter().copied().collect()),
        ObservationMatrix::Factored { .. } => {
            let mut sets = estimates_in_blocks(model, pm, logs, p, obs, &[&solution.values, values])?;
            let estimate = sets.pop().expect("two estimates");
            let g = |r: usize| weights.map_or(1.0, |g| g[obs.joint[r]]);
            solution.residual = obs.y.iter().zip(&sets[0]).enumerate().map(|(r, (y, e))| g(r) * y - g(r) * e).collect();
            Ok(estimate)
        }
    }
}
