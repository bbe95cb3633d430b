//! The simulated regressor `W_s` (IDIM-IV's instruments, DIDIM's regressor): the closed loop
//! replayed with the estimate as the robot, its states at the observation's sample times, the
//! rows built as the measured ones are (same columns, same row order, the same rows left out).

use super::LoopInputs;
use crate::dynamics::Coulomb;
use crate::error::Result;
use crate::identification::Observation;
use nalgebra::{DMatrix, DVector};

/// `G W_s` for the estimate `values` into `z` (`g` each row's weight, 0 on rows left out,
/// whose rows of `z` are left as they are: zero). `z` is reused from one iteration to the
/// next (tens of megabytes: allocating it afresh costs more in page faults than filling it).
pub fn simulated_regressor(obs: &Observation, inputs: &LoopInputs, values: &[f64], g: &DVector<f64>, z: &mut DMatrix<f64>) -> Result<()> {
    let (model, pm) = (inputs.model, inputs.pm);
    let robot = pm.to_model_with_prior(model, values)?;
    let (n, p) = (model.dof(), pm.len());
    assert_eq!(z.shape(), (obs.y.len(), p), "the simulated regressor's shape");
    let mut ws = pm.workspace(model);
    let mut rows = vec![0.0; n * p];
    for (e, x) in obs.experiments.iter().enumerate() {
        if x.settled.decimate > 1 {
            let series = decimated_series(obs, inputs, &robot, e)?;
            fill(z, obs, e, g, |j, c, k| series[j * p + c][k]);
            continue;
        }
        let states = inputs.closed_loop.states_at(&robot, inputs.t_start[e], &x.t)?;
        let mut at = StateBuffers::new(n);
        for k in 0..x.t.len() {
            at.rows(inputs, &states, k, &mut ws, &mut rows);
            for j in 0..n {
                let r = obs.rows_of(e, j).start + k;
                if g[r] != 0.0 {
                    for c in 0..p {
                        z[(r, c)] = g[r] * rows[j * p + c];
                    }
                }
            }
        }
    }
    Ok(())
}

/// One simulated state's positions, velocities and accelerations, gathered across joints.
struct StateBuffers {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

impl StateBuffers {
    fn new(n: usize) -> StateBuffers {
        StateBuffers { q: vec![0.0; n], qd: vec![0.0; n], qdd: vec![0.0; n] }
    }

    /// The observation rows (`n x p`, row-major) at sample `k` of `states`.
    fn rows(&mut self, inputs: &LoopInputs, states: &crate::simulation::SimulatedStates, k: usize, ws: &mut crate::parameters::RowsWorkspace, rows: &mut [f64]) {
        for j in 0..self.q.len() {
            (self.q[j], self.qd[j], self.qdd[j]) = (states.q[j][k], states.qd[j][k], states.qdd[j][k]);
        }
        inputs.pm.rows_into(inputs.model, ws, &self.q, &self.qd, &self.qdd, Coulomb::Sign, rows);
    }
}

/// Experiment `e`'s rows of `z` from `value(j, c, k)` (joint, column, sample), weighted.
fn fill(z: &mut DMatrix<f64>, obs: &Observation, e: usize, g: &DVector<f64>, value: impl Fn(usize, usize, usize) -> f64) {
    let (n, p) = (obs.cols.len(), z.ncols());
    for j in 0..n {
        let start = obs.rows_of(e, j).start;
        for k in 0..obs.experiments[e].t.len() {
            let r = start + k;
            if g[r] != 0.0 {
                for c in 0..p {
                    z[(r, c)] = g[r] * value(j, c, k);
                }
            }
        }
    }
}

/// The rows of experiment `e` at every kept full-rate sample, each series (joint `j`, column
/// `c`: `j p + c`) passed through the experiment's parallel decimation as `W`'s are: with a
/// dead band before the decimation, the measured robot's rest samples read as zeros in its
/// rows' series as they do in `W` and `Y` (DIDIM's `Y = W_s chi` then holds on the decimated
/// rows; IDIM-IV's instruments mimic `W`).
fn decimated_series(obs: &Observation, inputs: &LoopInputs, robot: &crate::model::Model, e: usize) -> Result<Vec<Vec<f64>>> {
    let (model, pm, p) = (inputs.model, inputs.pm, inputs.processing);
    let (n, np) = (model.dof(), pm.len());
    let x = &obs.experiments[e];
    let log = &inputs.logs[e];
    let range = crate::identification::observation::kept_range(log, &x.settled)?;
    let t = &log.t[range];
    let states = inputs.closed_loop.states_at(robot, inputs.t_start[e], t)?;
    let mut ws = pm.workspace(model);
    let mut rows = vec![0.0; n * np];
    let mut series = vec![vec![0.0; t.len()]; n * np];
    let mut at = StateBuffers::new(n);
    for k in 0..t.len() {
        at.rows(inputs, &states, k, &mut ws, &mut rows);
        for (i, v) in rows.iter().enumerate() {
            series[i][k] = *v;
        }
    }
    // Only the structural entries can be non-zero: the others stay zero, undecimated.
    let mut out = vec![vec![0.0; x.t.len()]; n * np];
    let structural: Vec<usize> = pm.structure.iter().map(|en| en.row * np + en.col).collect();
    let inputs_: Vec<&[f64]> = structural.iter().map(|&i| series[i].as_slice()).collect();
    let rest = crate::identification::observation::rest_before_decimation(log, p, &x.settled)?;
    let zero: Vec<Option<&[bool]>> = match &rest {
        Some(rest) => pm.structure.iter().map(|en| rest[en.row].as_deref()).collect(),
        None => Vec::new(),
    };
    let decimated = crate::signal::decimate_many_zeroed_on(&inputs_, &zero, x.settled.decimate, p.padding, p.decimate_offset, p.threads)?;
    for (&i, d) in structural.iter().zip(decimated) {
        if d.len() != x.t.len() {
            return Err(crate::error::Error::numerical(format!("the simulated regressor decimated to {} samples, the observation has {}", d.len(), x.t.len())));
        }
        out[i] = d;
    }
    Ok(out)
}
