//! The simulated regressor `W_s` (IDIM-IV's instruments, DIDIM's regressor): the closed loop
//! replayed with the estimate as the robot, its states at the observation's sample times, the
//! rows built as the measured ones are (same columns, same row order, the same rows left out).

use super::LoopInputs;
use crate::dynamics::Coulomb;
use crate::error::Result;
use crate::identification::Observation;
use nalgebra::{DMatrix, DVector};

/// `G W_s` for the estimate `values` (`g` each row's weight, 0 on rows left out).
pub fn simulated_regressor(obs: &Observation, inputs: &LoopInputs, values: &[f64], g: &DVector<f64>) -> Result<DMatrix<f64>> {
    let (model, pm) = (inputs.model, inputs.pm);
    let robot = pm.to_model_with_prior(model, values)?;
    let (n, p) = (model.dof(), pm.len());
    let mut z = DMatrix::zeros(obs.y.len(), p);
    let mut ws = pm.workspace(model);
    let mut rows = vec![0.0; n * p];
    for (e, x) in obs.experiments.iter().enumerate() {
        let states = inputs.closed_loop.states_at(&robot, inputs.t_start[e], &x.t)?;
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for k in 0..x.t.len() {
            for j in 0..n {
                (q[j], qd[j], qdd[j]) = (states.q[j][k], states.qd[j][k], states.qdd[j][k]);
            }
            pm.rows_into(model, &mut ws, &q, &qd, &qdd, Coulomb::Sign, &mut rows);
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
    Ok(z)
}
