//! The sampled and filtered system `Y = W chi + rho` (paper eq. 5-6): derivatives from the
//! positions, observation rows at every kept sample, then parallel decimation of `Y` and of
//! every column of `W` (section III, after eq. 10).

use super::config::{Derivatives, Processing};
use super::log::Log;
use super::parameters::ParameterModel;
use crate::dynamics::{Coulomb, Data};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::signal::{butter, central_difference, decimate, filtfilt};
use nalgebra::{DMatrix, DVector};

/// The stacked, filtered system. Rows are grouped by joint: joint 0's samples first.
#[derive(Debug, Clone)]
pub struct Observation {
    pub w: DMatrix<f64>,
    pub y: DVector<f64>,
    /// Joint of each row.
    pub joint: Vec<usize>,
    /// Time of each decimated sample (same for every joint).
    pub t: Vec<f64>,
}

/// Positions, velocities and accelerations per the processing settings (full length).
pub fn joint_states(log: &Log, p: &Processing) -> Result<(Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<Vec<f64>>)> {
    let dt = p.dt.unwrap_or(log.dt);
    match p.derivatives {
        Derivatives::Logged => {
            let qd = log.qd.clone().ok_or_else(|| Error::data(&log.source, "no velocity columns"))?;
            let qdd = log.qdd.clone().ok_or_else(|| Error::data(&log.source, "no acceleration columns"))?;
            Ok((log.q.clone(), qd, qdd))
        }
        Derivatives::Filtered => {
            let fc = p.lowpass_cutoff.unwrap_or(0.1 / dt);
            let wn = fc * 2.0 * dt;
            if wn >= 1.0 {
                return Err(Error::setting(
                    "processing.lowpass_cutoff",
                    format!("{fc} Hz is not below the Nyquist frequency {} Hz", 0.5 / dt),
                ));
            }
            let tf = butter(p.lowpass_order, wn)?;
            let mut q = Vec::new();
            let mut qd = Vec::new();
            let mut qdd = Vec::new();
            for qj in &log.q {
                let qf = filtfilt(&tf, qj, p.padding)?;
                let v = central_difference(&qf, dt);
                qdd.push(central_difference(&v, dt));
                qd.push(v);
                q.push(qf);
            }
            Ok((q, qd, qdd))
        }
    }
}

/// Build the decimated observation system of a log.
pub fn build_observation(model: &Model, pm: &ParameterModel, log: &Log, p: &Processing) -> Result<Observation> {
    let n = model.dof();
    let np = pm.len();
    let (q, qd, qdd) = joint_states(log, p)?;
    let total = log.len();
    if p.drop_start + p.drop_end + 2 >= total {
        return Err(Error::data(
            &log.source,
            format!("{total} samples: nothing left after dropping {} + {} border samples", p.drop_start, p.drop_end),
        ));
    }
    let range = p.drop_start..total - p.drop_end;
    let m = range.len();
    // series[j * np + c]: column c of joint j's rows over time.
    let mut series = vec![vec![0.0; m]; n * np];
    let mut data = Data::new(model);
    let mut scratch = vec![0.0; pm.scratch_len()];
    let mut rows = vec![0.0; n * np];
    let (mut qs, mut qds, mut qdds) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for (s, k) in range.clone().enumerate() {
        for j in 0..n {
            qs[j] = q[j][k];
            qds[j] = qd[j][k];
            qdds[j] = qdd[j][k];
        }
        pm.rows_into(model, &mut data, &mut scratch, &qs, &qds, &qdds, Coulomb::Sign, &mut rows);
        for (i, v) in rows.iter().enumerate() {
            series[i][s] = *v;
        }
    }
    let dec = |x: &[f64]| -> Result<Vec<f64>> {
        if x.iter().all(|v| *v == 0.0) {
            let (_, len) = crate::signal::decimate_len(x.len(), p.decimate, p.decimate_offset);
            return Ok(vec![0.0; len]);
        }
        decimate(x, p.decimate, p.padding, p.decimate_offset)
    };
    let t_dec = dec(&log.t[range.clone()])?;
    let nout = t_dec.len();
    let rows_total = n * nout;
    if rows_total <= np {
        return Err(Error::data(
            &log.source,
            format!("{rows_total} rows after decimation by {} for {np} parameters: need more rows than parameters", p.decimate),
        ));
    }
    let mut w = DMatrix::zeros(rows_total, np);
    let mut y = DVector::zeros(rows_total);
    let mut joint = vec![0; rows_total];
    for j in 0..n {
        let yj = dec(&log.tau[j][range.clone()])?;
        for k in 0..nout {
            y[j * nout + k] = yj[k];
            joint[j * nout + k] = j;
        }
        for c in 0..np {
            let col = dec(&series[j * np + c])?;
            for k in 0..nout {
                w[(j * nout + k, c)] = col[k];
            }
        }
    }
    Ok(Observation { w, y, joint, t: t_dec })
}
