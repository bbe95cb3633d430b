//! The sampled and filtered system `Y = W chi + rho` (paper eq. 5-6): derivatives from the
//! positions, observation rows at every kept sample, then parallel decimation of `Y` and of
//! every column of `W` (section III, after eq. 10).

use super::config::{Derivatives, Processing};
use super::log::Log;
use super::parameters::ParameterModel;
use crate::dynamics::{Coulomb, Data};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::signal::{butter, central_difference, filtfilt};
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
    /// Whether each row enters the least squares (false: inside the velocity dead band
    /// `processing.min_velocity`; such rows are zero in `w` and `y`).
    pub used: Vec<bool>,
}

impl Observation {
    /// Rows of joint `j` (rows are grouped by joint, each joint has `t.len()` rows).
    pub fn joint_rows(&self, j: usize) -> std::ops::Range<usize> {
        let m = self.t.len();
        j * m..(j + 1) * m
    }
    /// Rows that enter the least squares.
    pub fn used_rows(&self) -> usize {
        self.used.iter().filter(|u| **u).count()
    }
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
                let mut qf = filtfilt(&tf, qj, p.padding)?;
                if p.hold_midpoint {
                    // The torque logged at t_k was held over [t_k, t_k + T]: pair it with the
                    // state at t_k + T/2 (linear interpolation, a gain of cos(w T / 2) ~ 1).
                    for k in 0..qf.len().saturating_sub(1) {
                        qf[k] = 0.5 * (qf[k] + qf[k + 1]);
                    }
                    if let [.., a, b] = qf.as_mut_slice() {
                        // The last midpoint extrapolated: q_N + (q_N - q_(N-1)) / 2, with *a
                        // already the midpoint (q_(N-1) + q_N) / 2.
                        *b = 2.0 * *b - *a;
                    }
                }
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
    super::config::check_min_velocity("processing.min_velocity", p.min_velocity)?;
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
    // series[s]: entry pm.structure[s] (row j, column c) of the observation rows over time.
    let structure = &pm.structure;
    let mut series = vec![vec![0.0; m]; structure.len()];
    let mut data = Data::new(model);
    let mut scratch = vec![0.0; pm.scratch_len()];
    // Rows of a block of samples, then copied series by series (cache-friendly transpose).
    const BLOCK: usize = 256;
    let mut block = vec![0.0; BLOCK * n * np];
    let (mut qs, mut qds, mut qdds) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let start = range.start;
    for b0 in (0..m).step_by(BLOCK) {
        let len = BLOCK.min(m - b0);
        for s in 0..len {
            let k = start + b0 + s;
            for j in 0..n {
                qs[j] = q[j][k];
                qds[j] = qd[j][k];
                qdds[j] = qdd[j][k];
            }
            let rows = &mut block[s * n * np..(s + 1) * n * np];
            pm.rows_into(model, &mut data, &mut scratch, &qs, &qds, &qdds, Coulomb::Sign, rows);
        }
        for (si, &e) in structure.iter().enumerate() {
            let dst = &mut series[si][b0..b0 + len];
            for (s, d) in dst.iter_mut().enumerate() {
                *d = block[s * n * np + e];
            }
        }
    }
    // Parallel decimation: Y and every non-zero column of W through the same filter.
    let dec = |xs: &[&[f64]]| crate::signal::decimate_many(xs, p.decimate, p.padding, p.decimate_offset);
    let t_dec = dec(&[&log.t[range.clone()]])?.pop().expect("one signal");
    let nout = t_dec.len();
    let rows_total = n * nout;
    if rows_total <= np {
        return Err(Error::data(
            &log.source,
            format!("{rows_total} rows after decimation by {} for {np} parameters: need more rows than parameters", p.decimate),
        ));
    }
    let mut inputs: Vec<&[f64]> = (0..n).map(|j| &log.tau[j][range.clone()]).collect();
    inputs.extend(series.iter().map(|s| s.as_slice()));
    if p.min_velocity.is_some() {
        inputs.extend((0..n).map(|j| &qd[j][range.clone()]));
    }
    let outputs = dec(&inputs)?;
    let mut w = DMatrix::zeros(rows_total, np);
    let mut y = DVector::zeros(rows_total);
    let mut joint = vec![0; rows_total];
    for j in 0..n {
        for k in 0..nout {
            y[j * nout + k] = outputs[j][k];
            joint[j * nout + k] = j;
        }
    }
    for (si, &e) in structure.iter().enumerate() {
        let (j, c) = (e / np, e % np);
        for k in 0..nout {
            w[(j * nout + k, c)] = outputs[n + si][k];
        }
    }
    let mut used = vec![true; rows_total];
    if let Some(v_min) = p.min_velocity {
        // Velocity dead band: near rest the Coulomb column sign(qd) is decided by the noise of
        // the estimated velocity, while the joint's friction is a static force anywhere in
        // +-Fc; those rows are left out (zeroed, and not counted in the statistics).
        let base = n + structure.len();
        for j in 0..n {
            for k in 0..nout {
                if outputs[base + j][k].abs() < v_min {
                    let r = j * nout + k;
                    used[r] = false;
                    y[r] = 0.0;
                    w.row_mut(r).fill(0.0);
                }
            }
        }
        if used.iter().filter(|u| **u).count() <= np {
            return Err(Error::data(&log.source, format!("fewer rows than parameters outside the velocity dead band |qd| < {v_min}")));
        }
    }
    Ok(Observation { w, y, joint, t: t_dec, used })
}
