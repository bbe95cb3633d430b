//! The joint states `q, qd, qdd` of a log (paper section III, before eq. 5): the positions
//! low-passed zero-phase, the velocities and accelerations by central differences of them
//! (or of a logged velocity, or as logged).
//!
//! A long log keeps only the filtered positions (and a logged velocity): the derivatives of a
//! block of samples are computed when the block is, by the same operations as over the whole
//! log, so with the same bits ([`JointStates::block`]). Two thirds of the states' memory
//! (500 MiB of a 6-joint hour at 1 kHz) is then never held.

use super::config::{Derivatives, Processing};
use super::log::Log;
use crate::error::{Error, Result};
use crate::signal::{butter, central_difference, central_difference_at, filtfilt};
use std::borrow::Cow;
use std::ops::Range;

/// Positions, velocities and accelerations per the processing settings (full length), the
/// low-pass cut-off derived from the data when the config leaves it out.
pub fn joint_states(log: &Log, p: &Processing) -> Result<(Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<Vec<f64>>)> {
    let dt = p.dt.unwrap_or(log.dt);
    let fc = if p.derivatives == Derivatives::Logged { 0.0 } else { super::settle::lowpass_cutoff(p, log)? };
    let js = JointStates::new(log, p, dt, fc)?;
    let b = js.whole();
    Ok((b.q.into_owned(), b.qd.into_owned(), b.qdd.into_owned()))
}

/// The states of one log: what is stored (filtered positions; velocities when logged;
/// accelerations when logged), the rest derived on demand.
pub(super) struct JointStates<'l> {
    q: Cow<'l, [Vec<f64>]>,
    /// The logged velocity (filtered as the positions, unless `derivatives = "logged"`).
    qd: Option<Cow<'l, [Vec<f64>]>>,
    /// The logged acceleration (`derivatives = "logged"`).
    qdd: Option<&'l [Vec<f64>]>,
    dt: f64,
}

/// The states over a range of samples, one series per joint.
pub(super) struct States<'a> {
    pub q: &'a [Vec<f64>],
    pub qd: &'a [Vec<f64>],
    pub qdd: &'a [Vec<f64>],
    pub range: Range<usize>,
}

/// The states of a block of samples: `q, qd, qdd` per joint over the block (borrowed from
/// what is stored when the block is the whole log).
pub(super) struct Block<'a> {
    pub q: Cow<'a, [Vec<f64>]>,
    pub qd: Cow<'a, [Vec<f64>]>,
    pub qdd: Cow<'a, [Vec<f64>]>,
}

impl Block<'_> {
    /// Its states, indexed from the block's first sample.
    pub fn states(&self) -> States<'_> {
        States { q: &self.q, qd: &self.qd, qdd: &self.qdd, range: 0..self.q.first().map_or(0, |x| x.len()) }
    }
}

impl<'l> JointStates<'l> {
    /// The stored states of `log` at period `dt`, low-passed at `fc` Hz (unused when the
    /// derivatives are logged).
    pub fn new(log: &'l Log, p: &Processing, dt: f64, fc: f64) -> Result<JointStates<'l>> {
        let logged = |x: &'l Option<Vec<Vec<f64>>>, what: &str| x.as_deref().ok_or_else(|| Error::data(&log.source, format!("no {what} columns")));
        if p.derivatives == Derivatives::Logged {
            return Ok(JointStates { q: Cow::Borrowed(&log.q), qd: Some(Cow::Borrowed(logged(&log.qd, "velocity")?)), qdd: Some(logged(&log.qdd, "acceleration")?), dt });
        }
        let wn = fc * 2.0 * dt;
        if wn >= 1.0 {
            return Err(Error::setting("processing.lowpass_cutoff", format!("{fc} Hz is not below the Nyquist frequency {} Hz", 0.5 / dt)));
        }
        let tf = butter(p.lowpass_order, wn)?;
        // The torque logged at t_k was held over [t_k, t_k + T]: with `hold_midpoint` it is
        // paired with the state at t_k + T/2 (linear interpolation, a gain of cos(w T / 2) ~ 1).
        let smooth = |x: &[f64]| -> Result<Vec<f64>> {
            let mut f = filtfilt(&tf, x, p.padding)?;
            if p.hold_midpoint {
                to_midpoints(&mut f);
            }
            Ok(f)
        };
        let q = log.q.iter().map(|x| smooth(x)).collect::<Result<Vec<_>>>()?;
        // A logged velocity through the same low-pass as the positions (aligned with them).
        let qd = match p.derivatives {
            Derivatives::LoggedVelocity => Some(Cow::Owned(logged(&log.qd, "velocity")?.iter().map(|x| smooth(x)).collect::<Result<Vec<_>>>()?)),
            _ => None,
        };
        Ok(JointStates { q: Cow::Owned(q), qd, qdd: None, dt })
    }

    pub fn dof(&self) -> usize {
        self.q.len()
    }

    /// The whole velocity of joint `j`.
    pub fn qd(&self, j: usize) -> Cow<'_, [f64]> {
        match &self.qd {
            Some(v) => Cow::Borrowed(&v[j]),
            None => Cow::Owned(central_difference(&self.q[j], self.dt)),
        }
    }

    /// Every joint's whole states (the observation of a log that fits in memory).
    pub fn whole(&self) -> Block<'_> {
        let n = self.dof();
        let qd = match &self.qd {
            Some(v) => Cow::Borrowed(&v[..]),
            None => Cow::Owned((0..n).map(|j| self.qd(j).into_owned()).collect()),
        };
        let qdd = match self.qdd {
            Some(a) => Cow::Borrowed(a),
            None => Cow::Owned(qd.iter().map(|v| central_difference(v, self.dt)).collect()),
        };
        Block { q: Cow::Borrowed(&self.q[..]), qd, qdd }
    }

    /// The states over the samples `range`, the same bits as the whole series' there.
    pub fn block(&self, range: Range<usize>) -> Block<'static> {
        let n = self.dof();
        let len = self.q.first().map_or(0, |x| x.len());
        let dt = self.dt;
        let (mut bq, mut bqd, mut bqdd) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
        for j in 0..n {
            let q = &self.q[j];
            bq.push(q[range.clone()].to_vec());
            // The velocity one sample beyond the block on each side, for the acceleration.
            let ext = range.start.saturating_sub(1)..(range.end + 1).min(len);
            let v: Cow<[f64]> = match &self.qd {
                Some(v) => Cow::Borrowed(&v[j][ext.clone()]),
                None => Cow::Owned(ext.clone().map(|k| central_difference_at(|i| q[i], len, k, dt)).collect()),
            };
            bqd.push(range.clone().map(|k| v[k - ext.start]).collect());
            bqdd.push(match self.qdd {
                Some(a) => a[j][range.clone()].to_vec(),
                None => range.clone().map(|k| central_difference_at(|i| v[i - ext.start], len, k, dt)).collect(),
            });
        }
        Block { q: Cow::Owned(bq), qd: Cow::Owned(bqd), qdd: Cow::Owned(bqdd) }
    }
}

/// `x_k <- (x_k + x_(k+1)) / 2`, the last midpoint extrapolated.
fn to_midpoints(x: &mut [f64]) {
    for k in 0..x.len().saturating_sub(1) {
        x[k] = 0.5 * (x[k] + x[k + 1]);
    }
    if let [.., a, b] = x {
        // q_N + (q_N - q_(N-1)) / 2, with *a already the midpoint (q_(N-1) + q_N) / 2.
        *b = 2.0 * *b - *a;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log(n: usize, len: usize) -> Log {
        let t: Vec<f64> = (0..len).map(|k| k as f64 * 1e-3).collect();
        let q = (0..n).map(|j| t.iter().map(|t| (3.0 * t + j as f64).sin() + 0.01 * ((t * 1e4) as i64 % 7) as f64).collect()).collect();
        let qd = Some((0..n).map(|j| t.iter().map(|t| 3.0 * (3.0 * t + j as f64).cos()).collect()).collect());
        let qdd = Some((0..n).map(|j| t.iter().map(|t| -9.0 * (3.0 * t + j as f64).sin()).collect()).collect());
        Log { source: "test".into(), tau: vec![vec![0.0; len]; n], t, dt: 1e-3, q, qd, qdd, jitter: None }
    }

    #[test]
    fn a_block_has_the_bits_of_the_whole_states_there() {
        let l = log(2, 400);
        for derivatives in [Derivatives::Filtered, Derivatives::LoggedVelocity, Derivatives::Logged] {
            for midpoint in [false, true] {
                let p = Processing { derivatives, hold_midpoint: midpoint, ..Processing::default() };
                let js = JointStates::new(&l, &p, 1e-3, 40.0).unwrap();
                let whole = js.whole();
                for range in [0..400, 0..1, 0..2, 1..3, 37..211, 398..400, 399..400, 200..200] {
                    let b = js.block(range.clone());
                    for j in 0..2 {
                        let same = |a: &[f64], w: &[f64]| a.iter().zip(&w[range.clone()]).all(|(x, y)| x.to_bits() == y.to_bits()) && a.len() == range.len();
                        assert!(same(&b.q[j], &whole.q[j]) && same(&b.qd[j], &whole.qd[j]) && same(&b.qdd[j], &whole.qdd[j]), "{derivatives:?} {midpoint} {range:?}");
                    }
                }
                // The whole states are the central differences of the whole series.
                let qd = central_difference(&whole.q[0], 1e-3);
                if derivatives == Derivatives::Filtered {
                    assert_eq!(qd, whole.qd[0]);
                    assert_eq!(central_difference(&qd, 1e-3), whole.qdd[0]);
                }
            }
        }
    }
}
