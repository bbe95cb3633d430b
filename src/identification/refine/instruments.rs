//! The simulated regressor `W_s` (IDIM-IV's instruments, DIDIM's regressor): the closed loop
//! replayed with the estimate as the robot, its states at the observation's sample times, the
//! rows built as the measured ones are (same columns, same row order, the same rows left out).

use super::LoopInputs;
use crate::error::Result;
use crate::identification::observation::structural_series;
use crate::identification::Observation;
use crate::parameters::ParameterModel;
use nalgebra::{DMatrix, DVector};

/// `G W_s` for the estimate `values` into `z` (`g` each row's weight, 0 on rows left out,
/// whose rows of `z` are left as they are: zero). `z` is reused from one iteration to the
/// next (tens of megabytes: allocating it afresh costs more in page faults than filling it).
pub fn simulated_regressor(obs: &Observation, inputs: &LoopInputs, values: &[f64], g: &DVector<f64>, z: &mut DMatrix<f64>) -> Result<()> {
    let robot = inputs.pm.to_model_with_prior(inputs.model, values)?;
    assert_eq!(z.shape(), (obs.y.len(), inputs.pm.len()), "the simulated regressor's shape");
    for (e, x) in obs.experiments.iter().enumerate() {
        if x.settled.decimate > 1 {
            fill(z, obs, e, g, inputs.pm, &decimated_series(obs, inputs, &robot, e)?);
        } else {
            let states = inputs.closed_loop.states_at(&robot, inputs.t_start[e], &x.t)?;
            let all = structural_series(inputs.model, inputs.pm, &states.q, &states.qd, &states.qdd, inputs.processing.threads);
            fill(z, obs, e, g, inputs.pm, &all.chunks(x.t.len().max(1)).collect::<Vec<_>>());
        }
    }
    Ok(())
}

/// Experiment `e`'s rows of `z` from the series of `W_s`'s structural entries (`series[s]`
/// the entry `pm.structure[s]` at every row of its joint), weighted; the other entries are
/// zero in every row.
fn fill(z: &mut DMatrix<f64>, obs: &Observation, e: usize, g: &DVector<f64>, pm: &ParameterModel, series: &[impl AsRef<[f64]>]) {
    for (en, x) in pm.structure.iter().zip(series.iter().map(AsRef::as_ref)) {
        let rows = obs.rows_of(e, en.row);
        let mut col = z.column_mut(en.col);
        for (k, r) in rows.enumerate() {
            if g[r] != 0.0 {
                col[r] = g[r] * x[k];
            }
        }
    }
}

/// The series of experiment `e`'s structural entries at every kept full-rate sample (in
/// `pm.structure`'s order), passed through the experiment's parallel decimation as `W`'s
/// are: with a dead band before the decimation, the measured robot's rest samples read as
/// zeros in its rows' series as they do in `W` and `Y` (DIDIM's `Y = W_s chi` then holds on
/// the decimated rows; IDIM-IV's instruments mimic `W`).
fn decimated_series(obs: &Observation, inputs: &LoopInputs, robot: &crate::model::Model, e: usize) -> Result<Vec<Vec<f64>>> {
    let (pm, p) = (inputs.pm, inputs.processing);
    let x = &obs.experiments[e];
    let log = &inputs.logs[e];
    let range = crate::identification::observation::kept_range(log, &x.settled)?;
    let t = &log.t[range];
    let states = inputs.closed_loop.states_at(robot, inputs.t_start[e], t)?;
    let series = structural_series(inputs.model, pm, &states.q, &states.qd, &states.qdd, p.threads);
    let inputs_: Vec<&[f64]> = series.chunks(t.len().max(1)).collect();
    let zero: Vec<Option<&[bool]>> = match &inputs.rest[e] {
        Some(rest) => pm.structure.iter().map(|en| rest[en.row].as_deref()).collect(),
        None => Vec::new(),
    };
    let decimated = crate::signal::decimate_many_zeroed_on(&inputs_, &zero, x.settled.decimate, p.padding, p.decimate_offset, p.threads)?;
    if let Some(d) = decimated.iter().find(|d| d.len() != x.t.len()) {
        return Err(crate::error::Error::numerical(format!("the simulated regressor decimated to {} samples, the observation has {}", d.len(), x.t.len())));
    }
    Ok(decimated)
}
