//! Defaults that hold on real data: the processing settings a config leaves out are derived
//! from the experiment itself (its sampling rate, the band its motion excites, its speed),
//! each with the reason, and the conditions that silently bias a result are detected.
//!
//! - The excitation band `f_exc`: the frequency below which 99 % of the joint velocities'
//!   energy lies (periodogram of the positions, the worst joint).
//! - Decimation: the factor whose anti-aliasing filter (cut-off `0.8 fs / 2r`) sits at 10
//!   `f_exc`: that filter shapes `W` and `Y` alike (parallel filtering), so it may be low, but
//!   not into the motion.
//! - Low-pass cut-off: 2.5 times the decimation filter's cut-off (10 `f_exc` without
//!   decimation): the positions' filter must leave the band the decimation keeps intact (its
//!   roll-off would shape `W` but not `Y`), and no higher, since the double differentiation
//!   amplifies noise as `f^2` before the regressor, which is not linear in the state.
//!   On the EMPS this gives MATLAB's 100 Hz and decimation by 10.
//! - Borders: the transients of the position low-pass and of the decimation filter (their
//!   impulse responses down to 1e-3 of the peak), at both ends.
//! - Velocity dead band, when a Coulomb term is identified: 2 % of each joint's peak speed;
//!   below it `sign(qd)` follows the noise of the estimated velocity while the friction is a
//!   static force anywhere in `±Fc`.

use super::config::{Derivatives, Processing};
use super::log::Log;
use crate::error::{Error, Result};
use crate::signal::{cheby1, cheby1_sos, lfilter, TransferFunction};
use rustfft::{num_complex::Complex, FftPlanner};

/// A processing setting as used, and why.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Choice {
    pub key: String,
    pub value: String,
    /// Derived from the data (the config left it out).
    pub derived: bool,
    pub reason: String,
}

/// The processing of one experiment, every setting concrete.
#[derive(Debug, Clone)]
pub struct Settled {
    pub dt: f64,
    /// Low-pass cut-off of the positions [Hz] (unused with logged derivatives).
    pub lowpass_cutoff: f64,
    pub decimate: usize,
    pub drop_start: usize,
    pub drop_end: usize,
    /// Per joint; 0 = no dead band.
    pub min_velocity: Vec<f64>,
    /// The band the motion excites [Hz].
    pub excitation_hz: f64,
    pub choices: Vec<Choice>,
}

/// The frequency below which `share` of the velocities' energy lies, the worst joint
/// (periodograms of the detrended, Hann-windowed positions, averaged over segments of at
/// most 2^16 samples).
pub fn excitation_band(q: &[Vec<f64>], dt: f64, share: f64) -> f64 {
    let mut worst: f64 = 0.0;
    let mut planner = FftPlanner::<f64>::new();
    for x in q {
        let n = x.len();
        let len = n.next_power_of_two().min(1 << 16).max(8);
        let fft = planner.plan_fft_forward(len);
        let mut power = vec![0.0; len / 2 + 1];
        let mut start = 0;
        loop {
            let seg = &x[start..(start + len).min(n)];
            let m = seg.len() as f64;
            let (mean_t, mean_x) = ((m - 1.0) / 2.0, seg.iter().sum::<f64>() / m);
            let slope = seg.iter().enumerate().map(|(k, v)| (k as f64 - mean_t) * (v - mean_x)).sum::<f64>() / seg.iter().enumerate().map(|(k, _)| (k as f64 - mean_t).powi(2)).sum::<f64>().max(1e-300);
            let mut buf: Vec<Complex<f64>> = (0..len)
                .map(|k| {
                    let v = if k < seg.len() { seg[k] - mean_x - slope * (k as f64 - mean_t) } else { 0.0 };
                    let w = if k < seg.len() { 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / (m - 1.0).max(1.0)).cos() } else { 0.0 };
                    Complex::new(v * w, 0.0)
                })
                .collect();
            fft.process(&mut buf);
            for (k, p) in power.iter_mut().enumerate() {
                let f = k as f64 / (len as f64 * dt);
                *p += buf[k].norm_sqr() * f * f;
            }
            start += len;
            if start + len / 2 > n {
                break;
            }
        }
        let total: f64 = power.iter().sum();
        if total > 0.0 && total.is_finite() {
            let mut acc = 0.0;
            for (k, p) in power.iter().enumerate() {
                acc += p;
                if acc >= share * total {
                    worst = worst.max(k as f64 / (len as f64 * dt));
                    break;
                }
            }
        }
    }
    worst
}

/// The number of samples until the impulse response of `tf` stays below `1e-3` of its peak.
pub fn transient_len(tf: &TransferFunction) -> usize {
    const MAX: usize = 200_000;
    let mut zi = vec![0.0; tf.nfilt() - 1];
    let mut x = vec![0.0; 4096];
    x[0] = 1.0;
    let (mut peak, mut last_big, mut k0) = (0.0f64, 0usize, 0usize);
    loop {
        lfilter(tf, &mut x, &mut zi);
        for (i, v) in x.iter().enumerate() {
            peak = peak.max(v.abs());
            if v.abs() >= 1e-3 * peak {
                last_big = k0 + i;
            }
        }
        k0 += x.len();
        if k0 - last_big > 2048 || k0 >= MAX {
            return last_big + 1;
        }
        x.fill(0.0);
    }
}

/// The number of samples until the decimation filter's impulse response stays below 1e-3
/// of its peak (the second-order sections' response above `SOS_ABOVE`).
fn decimation_transient(r: usize) -> Result<usize> {
    if r <= crate::signal::SOS_ABOVE {
        return Ok(transient_len(&cheby1(8, 0.05, 0.8 / r as f64)?));
    }
    // The cascade's impulse response over 200 000 samples.
    let x = crate::signal::sos_impulse_response(&cheby1_sos(8, 0.05, 0.8 / r as f64)?, 200_000);
    let peak = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    Ok(x.iter().rposition(|v| v.abs() >= 1e-3 * peak).map_or(0, |k| k + 1))
}

/// The low-pass cut-off as [`settle`] chooses it.
pub fn lowpass_cutoff(p: &Processing, log: &Log) -> Result<f64> {
    Ok(settle(p, log, false, 1)?.lowpass_cutoff)
}

/// Every setting of `p` for this experiment (`coulomb`: a Coulomb term is identified).
pub fn settle(p: &Processing, log: &Log, coulomb: bool, params: usize) -> Result<Settled> {
    // The dead band is settled from the filtered velocities: Settled::settle_dead_band.
    let _ = coulomb;
    let dt = p.dt.unwrap_or(log.dt);
    let fs = 1.0 / dt;
    let n = log.q.len();
    let filtered = p.derivatives != Derivatives::Logged;
    let f_exc = excitation_band(&log.q, dt, 0.99);
    let mut choices = Vec::new();
    let decimate = match p.decimate {
        Some(r) => {
            choices.push(Choice { key: "decimate".into(), value: r.to_string(), derived: false, reason: "set in the config".into() });
            r
        }
        None => {
            let by_band = (0.4 * fs / (10.0 * f_exc).max(1e-12)).floor().max(1.0) as usize;
            // Keep at least 20 rows per joint and parameter.
            let by_rows = (log.len() / (20 * params.max(1))).max(1);
            let r = by_band.min(by_rows).max(1);
            choices.push(Choice { key: "decimate".into(), value: r.to_string(), derived: true, reason: format!("its anti-aliasing cut-off 0.8 fs / 2r = {:.3} Hz is 10 x the excitation band {f_exc:.3} Hz (99 % of the velocities' energy lies below it)", 0.4 * fs / r as f64) });
            r
        }
    };
    let fd = 0.4 * fs / decimate as f64;
    let nyquist = 0.5 * fs;
    let lowpass_cutoff = match p.lowpass_cutoff {
        Some(fc) => {
            choices.push(Choice { key: "lowpass_cutoff".into(), value: format!("{fc} Hz"), derived: false, reason: "set in the config".into() });
            fc
        }
        None => {
            let (fc, why) = if decimate > 1 {
                ((2.5 * fd).max(10.0 * f_exc), format!("2.5 x the decimation filter's cut-off {fd:.3} Hz, which then shapes W and Y alike"))
            } else {
                (10.0 * f_exc, format!("10 x the excitation band {f_exc:.3} Hz"))
            };
            let fc = fc.clamp(nyquist * 1e-3, 0.8 * nyquist);
            if filtered {
                choices.push(Choice { key: "lowpass_cutoff".into(), value: format!("{fc:.3} Hz"), derived: true, reason: why });
            }
            fc
        }
    };
    if filtered && !(lowpass_cutoff < nyquist) {
        return Err(Error::setting("processing.lowpass_cutoff", format!("{lowpass_cutoff} Hz is not below the Nyquist frequency {nyquist} Hz")));
    }
    let (drop_start, drop_end) = borders(p, filtered, lowpass_cutoff, dt, decimate, &mut choices)?;
    Ok(Settled { dt, lowpass_cutoff, decimate, drop_start, drop_end, min_velocity: vec![0.0; n], excitation_hz: f_exc, choices })
}

impl Settled {
    /// The velocity dead band of `n` joints, from their robust peak speeds (`peaks`, asked for only
    /// when the band is derived).
    pub fn settle_dead_band(&mut self, p: &Processing, n: usize, coulomb: bool, peaks: impl FnOnce() -> Vec<f64>) {
        let v = dead_band(p, n, coulomb, peaks, &mut self.choices);
        if !v.is_empty() {
            self.min_velocity = v;
        }
    }
}

/// Border samples dropped at each end: configured, or the filters' transients.
fn borders(p: &Processing, filtered: bool, fc: f64, dt: f64, decimate: usize, choices: &mut Vec<Choice>) -> Result<(usize, usize)> {
    // The transients only when a border is left to derive (their impulse responses cost
    // milliseconds).
    let mut transient = 2;
    if p.drop_start.is_none() || p.drop_end.is_none() {
        if filtered {
            let wn = 2.0 * fc * dt;
            transient += transient_len(&crate::signal::butter(p.lowpass_order, wn)?);
        }
        if decimate > 1 {
            transient += decimation_transient(decimate)?;
        }
    }
    let mut side = |key: &str, given: Option<usize>| match given {
        Some(v) => {
            choices.push(Choice { key: key.into(), value: v.to_string(), derived: false, reason: "set in the config".into() });
            v
        }
        None => {
            choices.push(Choice { key: key.into(), value: transient.to_string(), derived: true, reason: "the transients of the low-pass and decimation filters (impulse responses to 1e-3)".into() });
            transient
        }
    };
    Ok((side("drop_start", p.drop_start), side("drop_end", p.drop_end)))
}

/// A robust peak of a velocity: the 99.5th percentile of its magnitude (the value a sort
/// would put there, found without the sort); 0 for an empty series.
pub(super) fn robust_peak_speed(v: &[f64]) -> f64 {
    let mut s: Vec<f64> = v.iter().map(|x| x.abs()).collect();
    let k = s.len() * 995 / 1000;
    if k < s.len() { *s.select_nth_unstable_by(k, f64::total_cmp).1 } else { 0.0 }
}

/// The velocity dead band per joint: configured (one value for all), or 2 % of each
/// joint's peak speed when a Coulomb term is identified (empty: none).
fn dead_band(p: &Processing, n: usize, coulomb: bool, peaks: impl FnOnce() -> Vec<f64>, choices: &mut Vec<Choice>) -> Vec<f64> {
    match &p.min_velocity {
        Some(b) => {
            // Checked against the model's joint count when the observation is built.
            let v = b.per_joint(n, "processing.min_velocity").unwrap_or_else(|_| vec![0.0; n]);
            let none = v.iter().all(|x| *x == 0.0);
            choices.push(Choice { key: "min_velocity".into(), value: format!("{v:?}"), derived: false, reason: if none { "set in the config: no dead band".into() } else { "set in the config".into() } });
            v
        }
        None if !coulomb => Vec::new(),
        None => {
            let v: Vec<f64> = peaks().iter().map(|p| 0.02 * p).collect();
            let shown: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
            choices.push(Choice { key: "min_velocity".into(), value: format!("[{}]", shown.join(", ")), derived: true, reason: "2 % of each joint's peak speed: below it sign(qd) follows the noise of the estimated velocity".into() });
            v
        }
    }
}
