//! The sampled and filtered system `Y = W chi + rho` (paper eq. 5-6): derivatives from the
//! positions, observation rows at every kept sample, then parallel decimation of `Y` and of
//! every column of `W` (section III, after eq. 10).

use super::config::{Derivatives, Processing};
use super::log::Log;
use crate::dynamics::Coulomb;
use crate::parameters::{ParameterModel, RowsView};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::signal::{butter, central_difference, filtfilt};
use nalgebra::{DMatrix, DVector};

/// The sampled, filtered system `Y = W chi` of one or several experiments stacked: each
/// experiment a block of rows grouped by joint (joint 0's samples first).
#[derive(Debug, Clone)]
pub struct Observation {
    pub w: DMatrix<f64>,
    pub y: DVector<f64>,
    /// Joint of each row.
    pub joint: Vec<usize>,
    /// Whether each row enters the least squares (false: inside the velocity dead band
    /// `processing.min_velocity`; such rows are zero in `w` and `y`).
    pub used: Vec<bool>,
    /// The experiments, in row order.
    pub experiments: Vec<ExperimentRows>,
}

/// Where an experiment's rows are.
#[derive(Debug, Clone)]
pub struct ExperimentRows {
    pub name: String,
    /// Time of each decimated sample (the same for every joint).
    pub t: Vec<f64>,
    /// Its first row.
    pub start: usize,
}

impl Observation {
    /// Rows of joint `j` in experiment `e`.
    pub fn rows_of(&self, e: usize, j: usize) -> std::ops::Range<usize> {
        let x = &self.experiments[e];
        let m = x.t.len();
        x.start + j * m..x.start + (j + 1) * m
    }
    /// Rows of experiment `e`.
    pub fn experiment_rows(&self, e: usize) -> std::ops::Range<usize> {
        let x = &self.experiments[e];
        let n = self.joint.iter().max().map_or(0, |j| j + 1);
        x.start..x.start + n * x.t.len()
    }
    /// Rows of joint `j` in every experiment.
    pub fn joint_rows(&self, j: usize) -> impl Iterator<Item = usize> + '_ {
        (0..self.experiments.len()).flat_map(move |e| self.rows_of(e, j))
    }
    /// Rows that enter the least squares.
    pub fn used_rows(&self) -> usize {
        self.used.iter().filter(|u| **u).count()
    }

    /// Several experiments' systems one below the other.
    pub fn stack(parts: Vec<Observation>) -> Observation {
        let mut parts = parts.into_iter();
        let Some(mut out) = parts.next() else { panic!("stack needs at least one observation") };
        for o in parts {
            let base = out.y.len();
            let p = out.w.ncols();
            let mut w = DMatrix::zeros(base + o.y.len(), p);
            w.rows_mut(0, base).copy_from(&out.w);
            w.rows_mut(base, o.y.len()).copy_from(&o.w);
            out.w = w;
            out.y = out.y.iter().chain(o.y.iter()).copied().collect::<Vec<_>>().into();
            out.joint.extend(o.joint);
            out.used.extend(o.used);
            out.experiments.extend(o.experiments.into_iter().map(|x| ExperimentRows { start: x.start + base, ..x }));
        }
        out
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

/// Joint states `q, qd, qdd` per joint over a range of samples.
struct States<'a> {
    q: &'a [Vec<f64>],
    qd: &'a [Vec<f64>],
    qdd: &'a [Vec<f64>],
    range: std::ops::Range<usize>,
}

/// The structurally non-zero entries of the observation rows over the samples of `states`:
/// `series[s]` is entry `pm.structure[s]` over time; then, with known parameters, their
/// torque per joint.
fn observation_series(model: &Model, pm: &ParameterModel, states: &States) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let (n, np) = (model.dof(), pm.len());
    let m = states.range.len();
    let mut series = vec![vec![0.0; m]; pm.structure.len()];
    let mut known = if pm.known().is_empty() { Vec::new() } else { vec![vec![0.0; m]; n] };
    let mut ws = pm.workspace(model);
    // Rows of a block of samples, then copied series by series (cache-friendly transpose).
    const BLOCK: usize = 256;
    let mut block = vec![0.0; BLOCK * n * np];
    let (mut qs, mut qds, mut qdds) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for b0 in (0..m).step_by(BLOCK) {
        let len = BLOCK.min(m - b0);
        for s in 0..len {
            let k = states.range.start + b0 + s;
            for j in 0..n {
                qs[j] = states.q[j][k];
                qds[j] = states.qd[j][k];
                qdds[j] = states.qdd[j][k];
            }
            pm.rows_into(model, &mut ws, &qs, &qds, &qdds, Coulomb::Sign, &mut block[s * n * np..(s + 1) * n * np]);
            for (j, k) in known.iter_mut().enumerate() {
                k[b0 + s] = ws.known_torque()[j];
            }
        }
        for (si, &e) in pm.structure.iter().enumerate() {
            for (s, d) in series[si][b0..b0 + len].iter_mut().enumerate() {
                *d = RowsView::new(&block[s * n * np..(s + 1) * n * np], np).get(e);
            }
        }
    }
    (series, known)
}

/// The samples kept after dropping the borders.
fn kept_range(log: &Log, p: &Processing) -> Result<std::ops::Range<usize>> {
    let total = log.len();
    if p.drop_start.saturating_add(p.drop_end).saturating_add(2) >= total {
        return Err(Error::data(&log.source, format!("{total} samples: nothing left after dropping {} + {} border samples", p.drop_start, p.drop_end)));
    }
    Ok(p.drop_start..total - p.drop_end)
}

/// Build the decimated observation system of a log.
pub fn build_observation(model: &Model, pm: &ParameterModel, log: &Log, p: &Processing) -> Result<Observation> {
    let (n, np) = (model.dof(), pm.len());
    super::config::check_min_velocity("processing.min_velocity", p.min_velocity)?;
    let (q, qd, qdd) = joint_states(log, p)?;
    let range = kept_range(log, p)?;
    let (series, known) = observation_series(model, pm, &States { q: &q, qd: &qd, qdd: &qdd, range: range.clone() });
    // Known parameters: their torque is not to be explained by the identified ones.
    let tau: Vec<Vec<f64>> = (0..n)
        .map(|j| {
            let t = &log.tau[j][range.clone()];
            match known.get(j) {
                Some(k) => t.iter().zip(k).map(|(a, b)| a - b).collect(),
                None => t.to_vec(),
            }
        })
        .collect();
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
    let mut inputs: Vec<&[f64]> = tau.iter().map(|t| t.as_slice()).collect();
    inputs.extend(series.iter().map(|s| s.as_slice()));
    if p.min_velocity.is_some() {
        inputs.extend((0..n).map(|j| &qd[j][range.clone()]));
    }
    let outputs = dec(&inputs)?;
    let mut obs = Observation {
        w: DMatrix::zeros(rows_total, np),
        y: DVector::zeros(rows_total),
        joint: (0..rows_total).map(|r| r / nout).collect(),
        used: vec![true; rows_total],
        experiments: vec![ExperimentRows { name: log.source.clone(), t: t_dec, start: 0 }],
    };
    for j in 0..n {
        for k in 0..nout {
            obs.y[j * nout + k] = outputs[j][k];
        }
    }
    for (si, e) in pm.structure.iter().enumerate() {
        for k in 0..nout {
            obs.w[(e.row * nout + k, e.col)] = outputs[n + si][k];
        }
    }
    if let Some(v_min) = p.min_velocity {
        obs.apply_dead_band(&outputs[n + pm.structure.len()..], v_min);
        if obs.used_rows() <= np {
            return Err(Error::data(&log.source, format!("fewer rows than parameters outside the velocity dead band |qd| < {v_min}")));
        }
    }
    Ok(obs)
}

impl Observation {
    /// Velocity dead band: near rest the Coulomb column sign(qd) is decided by the noise of
    /// the estimated velocity, while the joint's friction is a static force anywhere in
    /// +-Fc; rows whose (decimated) velocity `qd[j]` is below `v_min` are left out (zeroed,
    /// and not counted in the statistics).
    fn apply_dead_band(&mut self, qd: &[Vec<f64>], v_min: f64) {
        let nout = self.experiments[0].t.len();
        for (j, v) in qd.iter().enumerate() {
            for k in 0..nout {
                if v[k].abs() < v_min {
                    let r = j * nout + k;
                    self.used[r] = false;
                    self.y[r] = 0.0;
                    self.w.row_mut(r).fill(0.0);
                }
            }
        }
    }
}
