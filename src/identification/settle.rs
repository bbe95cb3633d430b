//! Defaults that hold on real data: the processing settings a config leaves out are derived
//! from the experiment itself (its sampling rate, its noise, the band its motion excites, its
//! speed), each with the reason, and the conditions that silently bias a result are detected.
//!
//! Each joint's position spectrum ([`position_spectrum`]) gives a noise floor (encoder noise
//! and quantisation are white; the median of the spectrum's top half), the motion band `B`
//! (99 % of the velocity energy above that floor; the worst joint) and the noise-limited band
//! `f_n` (where the floor, differentiated twice, reaches 1e-4 of the motion's acceleration
//! energy; the most limited joint). Then:
//!
//! - Decimation: the factor whose anti-aliasing filter (cut-off `f_d = 0.8 fs / 2r`) sits at
//!   `f_n`, kept within `[2 B, 32 B]`. That filter shapes `W` and `Y` alike (parallel
//!   filtering): it cuts the noise of the regressor's acceleration terms without distorting
//!   the motion, where a low-pass on the positions alone would distort it. Not into the
//!   motion (2 B), and no lower than the motion needs (32 B: a log without noise keeps its
//!   band). At most a factor that leaves 20 rows per joint and parameter.
//! - Low-pass cut-off of the positions: 4 times the decimation filter's cut-off (its roll-off,
//!   which shapes `W` but not `Y`, then falls where the parallel filter removes `W` and `Y`
//!   alike: its attenuation at the decimation filter's cut-off is 1.5e-5, against 4e-3 at
//!   twice, which biased the corpus's noisiest case 4-5 fold), and at least 8 B.
//! - Borders: the transients of the position low-pass and of the decimation filter (their
//!   impulse responses down to 1e-3 of the peak), at both ends.
//! - Velocity dead band, when a Coulomb term is identified ([`super::dead_band`]): 2 % of
//!   each joint's peak speed (below it `sign(qd)` follows the noise of the estimated velocity
//!   while the friction is a static force anywhere in `±Fc`), or the speed the low-pass
//!   smears into a joint stuck at a reversal when that is more.
//!
//! Measured on the defaults corpus (README, "Defaults"): the band of the raw periodogram put
//! white encoder noise of 1e-4 rad at 470-490 Hz for motion below 1 Hz.

use super::config::{DeadBandStage, Derivatives, Processing};
use super::log::Log;
use crate::error::{Error, Result};
use crate::signal::{cheby1, cheby1_sos, lfilter, position_spectrum, PositionSpectrum, TransferFunction};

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
    /// Decimated rows left out at the start and the end: the decimation filter's transient,
    /// when that border is derived (0 beside a `drop_start`/`drop_end` the config gives).
    pub edge_start: usize,
    pub edge_end: usize,
    /// Per joint; 0 = no dead band.
    pub min_velocity: Vec<f64>,
    /// The band the motion excites [Hz]: the widest joint's.
    pub excitation_hz: f64,
    /// The noise-limited band [Hz]: the most limited moving joint's.
    pub noise_limited_hz: f64,
    /// Each joint's position spectrum: floor, band, noise-limited band.
    pub spectra: Vec<PositionSpectrum>,
    pub choices: Vec<Choice>,
}

/// The motion band (the widest joint's) and the noise-limited band (the most limited moving
/// joint's) of a log's spectra; an error when no joint moves above its noise floor.
pub fn bands(spectra: &[PositionSpectrum], source: &str) -> Result<(f64, f64)> {
    let band = spectra.iter().map(|s| s.band_hz).fold(0.0, f64::max);
    if !(band > 0.0) {
        return Err(Error::data(source, "no joint's motion rises above its noise floor (every position spectrum is flat): there is no motion to identify from"));
    }
    let limited = spectra.iter().filter(|s| s.band_hz > 0.0).map(|s| s.noise_limited_hz).fold(f64::INFINITY, f64::min);
    Ok((band, limited))
}

/// The decimation filter's cut-off `f_d` the rules aim at: the noise-limited band within
/// `[2 B, 32 B]`.
pub fn decimation_target(band: f64, noise_limited: f64) -> f64 {
    noise_limited.clamp(2.0 * band, 32.0 * band)
}

/// What the rules doubt about a cut-off or decimation the config gives (settings the rules
/// derive avoid these): a low-pass within the motion band (its roll-off distorts W, not Y), a
/// decimation filter within it (it removes motion from W and Y), or a regressor band (the
/// lower of the two) far above the noise-limited band (the noise, differentiated twice, then
/// biases the estimate).
pub fn concerns(p: &Processing, st: &Settled) -> Vec<String> {
    let mut out = Vec::new();
    let (f_exc, f_n) = (st.excitation_hz, st.noise_limited_hz);
    let fd = if st.decimate > 1 { 0.4 / (st.dt * st.decimate as f64) } else { f64::INFINITY };
    let filtered = p.derivatives != Derivatives::Logged;
    if filtered && p.lowpass_cutoff.is_some() && st.lowpass_cutoff < 2.0 * f_exc {
        out.push(format!("the low-pass cut-off {:.3} Hz is within twice the motion band ({f_exc:.3} Hz): its roll-off distorts the motion W is built from, not Y", st.lowpass_cutoff));
    }
    if p.decimate.is_some() && fd < 1.5 * f_exc {
        out.push(format!("the decimation filter's cut-off {fd:.3} Hz is within 1.5 times the motion band ({f_exc:.3} Hz): it removes motion from W and Y"));
    }
    let band = if filtered { st.lowpass_cutoff.min(fd) } else { fd };
    if (p.lowpass_cutoff.is_some() || p.decimate.is_some()) && band > 4.0 * f_n {
        out.push(format!("the regressor keeps the band up to {band:.3} Hz, more than 4 times the noise-limited band {f_n:.3} Hz: the encoder noise, differentiated twice, swamps the acceleration there and biases the estimate"));
    }
    out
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
/// of its peak (the second-order sections' response above `SOS_ABOVE`). A function of the
/// factor alone, remembered per factor: a selection settles a dozen candidates, and each
/// response of the sections over 200 000 samples cost a millisecond and 1.6 MB of fresh pages.
fn decimation_transient(r: usize) -> Result<usize> {
    static KNOWN: std::sync::Mutex<Vec<(usize, usize)>> = std::sync::Mutex::new(Vec::new());
    let known = |r: usize| KNOWN.lock().ok().and_then(|k| k.iter().find(|(f, _)| *f == r).map(|(_, len)| *len));
    if let Some(len) = known(r) {
        return Ok(len);
    }
    let len = if r <= crate::signal::SOS_ABOVE {
        transient_len(&cheby1(8, 0.05, 0.8 / r as f64)?)
    } else {
        // The cascade's impulse response over 200 000 samples.
        let x = crate::signal::sos_impulse_response(&cheby1_sos(8, 0.05, 0.8 / r as f64)?, 200_000);
        let peak = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        x.iter().rposition(|v| v.abs() >= 1e-3 * peak).map_or(0, |k| k + 1)
    };
    if let Ok(mut k) = KNOWN.lock() {
        k.push((r, len));
    }
    Ok(len)
}

/// The low-pass cut-off as [`settle`] chooses it.
pub fn lowpass_cutoff(p: &Processing, log: &Log) -> Result<f64> {
    Ok(settle(p, log, false, 1)?.lowpass_cutoff)
}

/// Every setting of `p` for this experiment (`coulomb`: a Coulomb term is identified).
pub fn settle(p: &Processing, log: &Log, coulomb: bool, params: usize) -> Result<Settled> {
    settle_with(p, log, coulomb, params, None)
}

/// Each joint's position spectrum at the processing's period.
pub fn spectra(p: &Processing, log: &Log) -> Vec<PositionSpectrum> {
    let dt = p.dt.unwrap_or(log.dt);
    // One joint a thread (the same spectra whatever the count).
    crate::parallel::map_indexed(log.q.len(), p.threads, |j| position_spectrum(&log.q[j], dt))
}

/// [`settle`] with the log's [`spectra`] computed already (several settings of one log).
pub fn settle_with(p: &Processing, log: &Log, coulomb: bool, params: usize, spectra_given: Option<&[PositionSpectrum]>) -> Result<Settled> {
    // The dead band is settled from the filtered velocities: Settled::settle_dead_band.
    let _ = coulomb;
    let dt = p.dt.unwrap_or(log.dt);
    let fs = 1.0 / dt;
    let n = log.q.len();
    let filtered = p.derivatives != Derivatives::Logged;
    let spectra: Vec<PositionSpectrum> = spectra_given.map_or_else(|| spectra(p, log), |s| s.to_vec());
    let (f_exc, f_noise) = bands(&spectra, &log.source)?;
    let f_d = decimation_target(f_exc, f_noise);
    let mut choices = Vec::new();
    let decimate = match p.decimate {
        Some(r) => {
            choices.push(Choice { key: "decimate".into(), value: r.to_string(), derived: false, reason: "set in the config".into() });
            r
        }
        None => {
            let by_band = (0.4 * fs / f_d).floor().max(1.0) as usize;
            // Keep at least 20 rows per parameter.
            let by_rows = (n * log.len() / (20 * params.max(1))).max(1);
            let r = by_band.min(by_rows).max(1);
            let why = if f_noise < 2.0 * f_exc {
                format!("its anti-aliasing cut-off 0.8 fs / 2r = {:.3} Hz cuts the regressor's noise at 2 x the motion band {f_exc:.3} Hz (the noise already swamps the acceleration above {f_noise:.3} Hz)", 0.4 * fs / r as f64)
            } else if f_noise > 32.0 * f_exc {
                format!("its anti-aliasing cut-off 0.8 fs / 2r = {:.3} Hz keeps 32 x the motion band {f_exc:.3} Hz (the noise reaches 1e-4 of the acceleration only at {})", 0.4 * fs / r as f64, if f_noise.is_finite() { format!("{f_noise:.3} Hz") } else { "no frequency: no noise floor".into() })
            } else {
                format!("its anti-aliasing cut-off 0.8 fs / 2r = {:.3} Hz sits at the noise-limited band {f_noise:.3} Hz, where the encoder noise differentiated twice reaches 1e-4 of the motion's acceleration (motion band {f_exc:.3} Hz)", 0.4 * fs / r as f64)
            };
            let why = if r < by_band { format!("{why}; limited to keep 20 rows per parameter") } else { why };
            choices.push(Choice { key: "decimate".into(), value: r.to_string(), derived: true, reason: why });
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
            let base = if decimate > 1 { fd } else { f_d };
            let fc = (4.0 * base).max(8.0 * f_exc).clamp(nyquist * 1e-3, 0.8 * nyquist);
            let why = if 4.0 * base >= 8.0 * f_exc {
                format!("4 x the decimation filter's cut-off {base:.3} Hz: its roll-off (which shapes W, not Y) then falls where the parallel filter removes W and Y alike")
            } else {
                format!("8 x the motion band {f_exc:.3} Hz: a positions' low-pass closer to the motion would distort W, not Y")
            };
            if filtered {
                choices.push(Choice { key: "lowpass_cutoff".into(), value: format!("{fc:.3} Hz"), derived: true, reason: why });
            }
            fc
        }
    };
    if filtered && !(lowpass_cutoff < nyquist) {
        return Err(Error::setting("processing.lowpass_cutoff", format!("{lowpass_cutoff} Hz is not below the Nyquist frequency {nyquist} Hz")));
    }
    let b = borders(p, filtered, lowpass_cutoff, dt, decimate, &mut choices)?;
    Ok(Settled { dt, lowpass_cutoff, decimate, drop_start: b.drop_start, drop_end: b.drop_end, edge_start: b.edge_start, edge_end: b.edge_end, min_velocity: vec![0.0; n], excitation_hz: f_exc, noise_limited_hz: f_noise, spectra, choices })
}

impl Settled {
    /// The velocity dead band of `n` joints, from their robust peak speeds (`peaks`, asked for only
    /// when the band is derived).
    pub fn settle_dead_band(&mut self, p: &Processing, n: usize, coulomb: bool, peaks: impl FnOnce() -> Vec<f64>) {
        let fc = (p.derivatives != Derivatives::Logged).then_some(self.lowpass_cutoff);
        let v = super::dead_band::dead_band(p, n, coulomb, fc, &self.spectra, peaks, &mut self.choices);
        if !v.is_empty() {
            self.min_velocity = v;
        }
        if self.min_velocity.iter().any(|v| *v > 0.0) {
            let stage = if self.masks_before_decimation(p) { "before-decimation" } else { "after-decimation" };
            let reason = match (p.dead_band_stage, p.torque_delay.is_some()) {
                (Some(_), _) => "set in the config".to_string(),
                (None, true) => "a torque delay shifts Y against W, so the rest samples cannot be masked in both before the filter".into(),
                (None, false) => "the rest samples are zeroed in Y and W alike before the parallel filter, which would otherwise smear their unexplained static friction into the moving rows".into(),
            };
            self.choices.push(Choice { key: "dead_band_stage".into(), value: stage.into(), derived: p.dead_band_stage.is_none(), reason });
        }
    }

    /// Whether decimated row `k` of `nout` lies in the decimation filter's transient at an end
    /// ([`Settled::edge_start`], [`Settled::edge_end`]).
    pub fn is_edge_row(&self, k: usize, nout: usize) -> bool {
        k < self.edge_start || k + self.edge_end >= nout
    }

    /// Whether the dead band zeroes the rest samples before the parallel filter.
    pub fn masks_before_decimation(&self, p: &Processing) -> bool {
        let stage = p.dead_band_stage.unwrap_or(if p.torque_delay.is_some() { DeadBandStage::AfterDecimation } else { DeadBandStage::BeforeDecimation });
        stage == DeadBandStage::BeforeDecimation && self.min_velocity.iter().any(|v| *v > 0.0)
    }
}

/// What is left out at each end of an experiment: samples before the filters, rows after.
struct Borders {
    drop_start: usize,
    drop_end: usize,
    edge_start: usize,
    edge_end: usize,
}

/// Border samples dropped at each end (configured, or the low-pass filter's transient and the
/// central differences' sample), and where a border is derived, the decimation filter's
/// transient as rows left out after it. The decimation filter starts on the kept range's edge
/// samples, whose noise (the acceleration's, in `W`; not in `Y`) its slow response carries
/// over that many rows: dropping input samples instead only moves the edge.
fn borders(p: &Processing, filtered: bool, fc: f64, dt: f64, decimate: usize, choices: &mut Vec<Choice>) -> Result<Borders> {
    // The transients only when a border is left to derive (their impulse responses cost
    // milliseconds).
    let (mut transient, mut edge) = (2, 0);
    if p.drop_start.is_none() || p.drop_end.is_none() {
        if filtered {
            let wn = 2.0 * fc * dt;
            transient += transient_len(&crate::signal::butter(p.lowpass_order, wn)?);
        }
        if decimate > 1 {
            edge = decimation_transient(decimate)?.div_ceil(decimate);
        }
    }
    let mut side = |key: &str, given: Option<usize>| match given {
        Some(v) => {
            choices.push(Choice { key: key.into(), value: v.to_string(), derived: false, reason: "set in the config".into() });
            (v, 0)
        }
        None => {
            let why = if filtered { "the low-pass filter's transient (its impulse response to 1e-3) and the central differences' sample" } else { "the central differences' sample" };
            choices.push(Choice { key: key.into(), value: transient.to_string(), derived: true, reason: why.into() });
            (transient, edge)
        }
    };
    let ((drop_start, edge_start), (drop_end, edge_end)) = (side("drop_start", p.drop_start), side("drop_end", p.drop_end));
    if edge > 0 {
        let ends = match (edge_start > 0, edge_end > 0) {
            (true, true) => "each end",
            (true, false) => "the start",
            _ => "the end",
        };
        choices.push(Choice { key: "edge_rows".into(), value: edge.to_string(), derived: true, reason: format!("decimated rows left out at {ends}: the decimation filter's transient (its impulse response to 1e-3 over {edge} rows of {decimate} samples), which carries the edge samples' noise into W and not into Y") });
    }
    Ok(Borders { drop_start, drop_end, edge_start, edge_end })
}
