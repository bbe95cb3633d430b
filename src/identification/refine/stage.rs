//! IDIM-IV or DIDIM as a stage of the identification: the closed loop built from the config,
//! the IDIM-WLS weights of the LS start, the loop run, the LS solution replaced by its result.

use super::{refine, LoopInputs, Method, Refined, Start};
use crate::consistency::{prior_of, ConsistencyMode};
use crate::error::{Error, Result};
use crate::identification::config::IdentifyOptions;
use crate::identification::log::Log;
use crate::identification::observation::rest_before_decimation;
use crate::identification::ls::LsSolution;
use crate::identification::solve::wls_weights;
use crate::identification::{Observation, ObservationMatrix};
use crate::model::Model;
use crate::parameters::ParameterModel;
use nalgebra::DVector;

/// IDIM-IV or DIDIM from the IDIM-LS `solution` (or the model's values), when the config asks
/// for one: `solution` then holds its values, standard deviations and residual.
pub(crate) fn stage(model: &Model, pm: &ParameterModel, logs: &[Log], obs: &Observation, solution: &mut LsSolution, weights: Option<&[f64]>, opts: &IdentifyOptions) -> Result<Option<Refined>> {
    let r = &opts.refinement;
    if r.method == Method::Ls {
        return Ok(None);
    }
    let spec = opts.closed_loop.as_ref().ok_or_else(|| Error::setting("estimation.method", "IDIM-IV and DIDIM need a [closed_loop] table"))?;
    let closed_loop = crate::simulation::ClosedLoop::new(spec, model)?;
    let weights = weights.map_or_else(|| if model.dof() > 1 { wls_weights(obs, solution, model.dof()) } else { vec![1.0] }, |w| w.to_vec());
    let prior = prior_of(model, pm);
    let t_start: Vec<f64> = logs.iter().map(|l| l.t[0]).collect();
    let rest = logs.iter().zip(&obs.experiments).map(|(l, x)| if x.settled.decimate > 1 { rest_before_decimation(l, &opts.processing, &x.settled) } else { Ok(None) }).collect::<Result<Vec<_>>>()?;
    let inputs = LoopInputs {
        model,
        pm,
        closed_loop: &closed_loop,
        t_start: &t_start,
        weights: &weights,
        excited: &solution.excited,
        consistency: (opts.estimation.consistency == ConsistencyMode::Lmi).then_some(&opts.consistency),
        prior: &prior,
        logs,
        rest: &rest,
        processing: &opts.processing,
        estimation: &opts.estimation,
    };
    let start = match r.start {
        Start::Ls => solution.values.clone(),
        Start::Model => pm.values_of(model),
    };
    let refined = refine(obs, &inputs, r, &start)?;
    solution.values = refined.update.values.clone();
    solution.std = refined.update.std.clone();
    solution.sigma_rho = refined.update.sigma;
    if let ObservationMatrix::Dense(w) = &obs.w {
        solution.residual = (&obs.y - w * DVector::from_column_slice(&solution.values)).iter().copied().collect();
    }
    Ok(Some(refined))
}
