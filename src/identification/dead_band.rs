//! The velocity dead band (part of [`super::settle`]): the rows of a joint whose estimated
//! velocity is too small for `sign(qd)` to be the friction's sign are left out of the fit
//! when a Coulomb term is identified.
//!
//! Derived, it is the larger of two speeds per joint:
//! - a share of the joint's peak speed ([`DEAD_BAND_FRACTION`], or
//!   `processing.dead_band_fraction`): below it `sign(qd)` follows the noise of the estimated
//!   velocity while the friction is a static force anywhere in `±Fc`;
//! - the speed the positions' low-pass smears into a stuck joint ([`smear_time`]): a joint
//!   that sticks at a reversal and leaves it with acceleration `a` reads about `a tau_f`
//!   while still at rest, with `tau_f ~ 0.05 / fc`. At a reversal of motion in the band `B`,
//!   `a ~ 2 pi B` times the peak speed, so this share is `2 pi B tau_f ~ 0.33 B / fc` (Butterworth
//!   order 4). It matters for fast motion under a low cut-off: on the 2-joint arm at 5 Hz
//!   (2.7 and 4.0 % on its joints) the model error at the rules' setting was 0.147 % with 2 %,
//!   0.117 % with 5 % (NOTES.md, "The dead band and the low-pass's smear").

use super::config::Processing;
use super::settle::Choice;
use crate::signal::{butter, filtfilt, Padding, PositionSpectrum};

/// The derived dead band's share of each joint's peak speed, unless
/// `processing.dead_band_fraction` gives one.
pub const DEAD_BAND_FRACTION: f64 = 0.02;

/// The velocity dead band per joint: configured (one value for all, or per joint), or derived
/// when a Coulomb term is identified (empty: none). `peaks`: each joint's robust peak speed
/// ([`robust_peak_speed`]), asked for only when the band is derived; `spectra`: each joint's
/// position spectrum (its motion band); `fc`: the positions' low-pass cut-off [Hz] (none:
/// the derivatives are logged, unfiltered).
pub(super) fn dead_band(p: &Processing, n: usize, coulomb: bool, fc: Option<f64>, spectra: &[PositionSpectrum], peaks: impl FnOnce() -> Vec<f64>, choices: &mut Vec<Choice>) -> Vec<f64> {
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
            let share = p.dead_band_fraction.unwrap_or(DEAD_BAND_FRACTION);
            let tau = fc.map_or(0.0, |fc| smear_time(p.lowpass_order) / fc);
            let smear: Vec<f64> = (0..n).map(|j| smear_share(spectra.get(j).map_or(0.0, |s| s.band_hz), tau)).collect();
            let v: Vec<f64> = peaks().iter().zip(&smear).map(|(p, s)| share.max(*s) * p).collect();
            let shown: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
            let given = if p.dead_band_fraction.is_some() { " (processing.dead_band_fraction)" } else { "" };
            let mut reason = format!("{} % of each joint's peak speed{given}: below it sign(qd) follows the noise of the estimated velocity", 100.0 * share);
            let above: Vec<String> = smear.iter().enumerate().filter(|(_, s)| **s > share).map(|(j, s)| format!("joint {} {:.2} %", j + 1, 100.0 * s)).collect();
            if !above.is_empty() {
                reason += &format!("; raised to the speed the low-pass smears into a joint stuck at a reversal (2 pi x its motion band x {:.3e} s): {}", tau, above.join(", "));
            }
            choices.push(Choice { key: "min_velocity".into(), value: format!("[{}]", shown.join(", ")), derived: true, reason });
            v
        }
    }
}

/// The share of the peak speed a low-pass of smear time `tau` [s] leaves in a joint stuck at
/// the reversals of motion in the band `band_hz`: `2 pi B tau`.
fn smear_share(band_hz: f64, tau: f64) -> f64 {
    if band_hz.is_finite() && band_hz > 0.0 { 2.0 * std::f64::consts::PI * band_hz * tau } else { 0.0 }
}

/// The smear time of the zero-phase Butterworth low-pass of `order` at a cut-off of 1 Hz
/// [s] (it scales as `1 / fc`): the first moment of its impulse response `h` over positive
/// lags, `int_0^inf t h(t) dt`. A velocity ramp `a t` leaving a rest at `t = 0` reads
/// `a tau_f` at the rest's edge after the filter (the zero-phase filter keeps a ramp; the
/// rest's kink is what it spreads). Measured on the filter at a normalised cut-off of 0.02,
/// where the sampling changes it by under 1 %: 0.0520 for order 4 (0.327 / 2 pi).
pub fn smear_time(order: usize) -> f64 {
    static BY_ORDER: [std::sync::OnceLock<f64>; 13] = [const { std::sync::OnceLock::new() }; 13];
    match BY_ORDER.get(order) {
        Some(cell) => *cell.get_or_init(|| measured_smear_time(order)),
        None => measured_smear_time(order),
    }
}

/// [`smear_time`] measured on the filter's impulse response.
fn measured_smear_time(order: usize) -> f64 {
    const WN: f64 = 0.02;
    let Ok(tf) = butter(order, WN) else { return 0.0 };
    // The impulse at the middle of a record long enough for the response to die out.
    let half = (40.0 / WN) as usize;
    let mut x = vec![0.0; 2 * half + 1];
    x[half] = 1.0;
    let Ok(h) = filtfilt(&tf, &x, Padding::Matlab) else { return 0.0 };
    let area: f64 = h.iter().sum();
    // Samples of 1 / (fs) with fs = 2 / WN at fc = 1 Hz.
    let dt = WN / 2.0;
    (0..=half).map(|k| k as f64 * dt * h[half + k]).sum::<f64>() / area
}

/// A robust peak of a velocity: the 99.5th percentile of its magnitude (the value a sort
/// would put there, found without the sort); 0 for an empty series.
pub(super) fn robust_peak_speed(v: &[f64]) -> f64 {
    let mut s: Vec<f64> = v.iter().map(|x| x.abs()).collect();
    let k = s.len() * 995 / 1000;
    if k < s.len() { *s.select_nth_unstable_by(k, f64::total_cmp).1 } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_smear_time_is_the_filtered_velocity_of_a_joint_leaving_a_rest() {
        // A velocity at rest, then a ramp a t: after the zero-phase low-pass it reads
        // a tau_f at the rest's edge, whatever the rate and cut-off.
        for (fs, fc) in [(1000.0, 61.5), (5000.0, 30.0), (1000.0, 10.0)] {
            let a = 3.0;
            let n = (20.0 * fs / fc) as usize;
            let v: Vec<f64> = (0..2 * n).map(|k| if k > n { a * (k - n) as f64 / fs } else { 0.0 }).collect();
            let tf = butter(4, 2.0 * fc / fs).unwrap();
            let f = filtfilt(&tf, &v, Padding::Matlab).unwrap();
            let expected = a * smear_time(4) / fc;
            assert!((f[n] - expected).abs() < 0.02 * expected, "fs {fs} fc {fc}: {} against {expected}", f[n]);
        }
        assert!((smear_time(4) * 2.0 * std::f64::consts::PI - 0.327).abs() < 0.005, "{}", smear_time(4));
    }
}
