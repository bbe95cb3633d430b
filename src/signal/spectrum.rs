//! What a sampled position's spectrum says about the log: the level of its noise floor and
//! the band its motion occupies above that floor.
//!
//! Encoder noise and quantisation are white or nearly so: their power spectral density is
//! flat up to the Nyquist frequency, while a robot's motion is band-limited and falls steeply
//! above its band. The floor is therefore read from the top half of the spectrum (its median,
//! robust to the motion's few high lines), and the band is the frequency below which 99 % of
//! the velocity energy *above that floor* lies. Taken from the raw periodogram instead, the
//! differentiated noise (its velocity spectrum grows as `f^2`) held more than 1 % of the
//! velocity energy at 1e-4 rad of noise, and the "band" came out near the Nyquist frequency.

use rustfft::{num_complex::Complex, FftPlanner};

/// The noise floor and the motion band of one position series.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PositionSpectrum {
    /// The floor's one-sided power spectral density [unit^2 / Hz].
    pub floor_psd: f64,
    /// The standard deviation of white noise with that floor, `sqrt(floor fs / 2)` [unit].
    pub noise_rms: f64,
    /// The frequency below which 99 % of the velocity energy above the floor lies [Hz]; 0
    /// when nothing rises above the floor (a joint at rest).
    pub band_hz: f64,
    /// The frequency up to which the floor, differentiated twice, holds less than
    /// [`NOISE_SHARE`] of the motion's acceleration energy (the motion's within 4 times its
    /// band) [Hz]: above it a regressor built from these positions is mostly noise. Infinite
    /// for a floor of zero.
    pub noise_limited_hz: f64,
    /// The frequency resolution of the estimate [Hz].
    pub resolution_hz: f64,
}

/// The share of the motion's acceleration energy the noise may reach in the band a
/// regressor is built on ([`PositionSpectrum::noise_limited_hz`]).
pub const NOISE_SHARE: f64 = 1e-4;

/// A bin counts as motion where the spectrum, smoothed over `2 SMOOTH + 1` bins, is this many
/// times the floor: a smoothed bin of white noise exceeds it with a chance below 1e-12.
const ABOVE_FLOOR: f64 = 10.0;
const SMOOTH: usize = 4;
/// The share of the velocity energy (above the floor) the band holds.
const SHARE: f64 = 0.99;

/// The spectrum of `x` sampled at `dt`: Welch's average of Hann-windowed, detrended
/// periodograms over segments of at most 2^16 samples.
pub fn position_spectrum(x: &[f64], dt: f64) -> PositionSpectrum {
    let (psd, resolution, segments) = periodogram(x, dt);
    let fs = 1.0 / dt;
    let floor = floor_of(&psd, segments);
    let smooth = smoothed(&psd);
    let (mut total, mut energy) = (0.0, vec![0.0; psd.len()]);
    for (k, (p, s)) in psd.iter().zip(&smooth).enumerate().skip(1) {
        if *s > ABOVE_FLOOR * floor {
            let f = k as f64 * resolution;
            energy[k] = (p - floor).max(0.0) * f * f;
            total += energy[k];
        }
    }
    let mut band = 0.0;
    if total > 0.0 && total.is_finite() {
        let mut acc = 0.0;
        for (k, e) in energy.iter().enumerate() {
            acc += e;
            if acc >= SHARE * total {
                band = k as f64 * resolution;
                break;
            }
        }
    }
    let noise_limited = noise_limited(&psd, &smooth, floor, band, resolution);
    PositionSpectrum { floor_psd: floor, noise_rms: (floor * 0.5 * fs).sqrt(), band_hz: band, noise_limited_hz: noise_limited, resolution_hz: resolution }
}

/// [`PositionSpectrum::noise_limited_hz`]: the motion's acceleration energy `A` within 4
/// times its band, and the `f` where the white floor's, `(2 pi)^4 N0 f^5 / 5`, reaches
/// `NOISE_SHARE A`. The motion's energy is counted near its band only: a stick-slip joint's
/// spikes, or a loop's jitter, hold much acceleration energy at high frequencies that is not
/// the motion a regressor should follow.
fn noise_limited(psd: &[f64], smooth: &[f64], floor: f64, band: f64, resolution: f64) -> f64 {
    let w4 = |f: f64| (2.0 * std::f64::consts::PI * f).powi(4);
    let top = ((4.0 * band / resolution).ceil() as usize).min(psd.len() - 1);
    let a: f64 = (1..=top).filter(|&k| smooth[k] > ABOVE_FLOOR * floor).map(|k| (psd[k] - floor).max(0.0) * w4(k as f64 * resolution) * resolution).sum();
    if a <= 0.0 {
        return 0.0;
    }
    if floor <= 0.0 {
        return f64::INFINITY;
    }
    (5.0 * NOISE_SHARE * a / (w4(1.0) * floor)).powf(0.2)
}

/// One-sided PSD estimate on bins `0..=len/2`, the bin width, and the segments averaged.
fn periodogram(x: &[f64], dt: f64) -> (Vec<f64>, f64, usize) {
    let n = x.len();
    let len = n.next_power_of_two().clamp(8, 1 << 16);
    let fft = FftPlanner::<f64>::new().plan_fft_forward(len);
    let mut psd = vec![0.0; len / 2 + 1];
    let (mut start, mut segments) = (0, 0usize);
    let mut buf = vec![Complex::new(0.0, 0.0); len];
    loop {
        let seg = &x[start..(start + len).min(n)];
        let m = seg.len();
        let window = |k: usize| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / (m as f64 - 1.0).max(1.0)).cos();
        let (a, b) = linear_trend(seg);
        let mut w2 = 0.0;
        for (k, c) in buf.iter_mut().enumerate() {
            *c = if k < m {
                let w = window(k);
                w2 += w * w;
                Complex::new((seg[k] - a - b * k as f64) * w, 0.0)
            } else {
                Complex::new(0.0, 0.0)
            };
        }
        fft.process(&mut buf);
        // One-sided: twice the two-sided density, but at DC and at Nyquist.
        let scale = 2.0 * dt / w2.max(1e-300);
        for (k, p) in psd.iter_mut().enumerate() {
            *p += buf[k].norm_sqr() * scale;
        }
        segments += 1;
        start += len;
        if start + len / 2 > n {
            break;
        }
    }
    for p in psd.iter_mut() {
        *p /= segments as f64;
    }
    (psd, 1.0 / (len as f64 * dt), segments)
}

/// The least-squares line `a + b k` through a segment.
fn linear_trend(seg: &[f64]) -> (f64, f64) {
    let m = seg.len() as f64;
    let (mean_k, mean_x) = ((m - 1.0) / 2.0, seg.iter().sum::<f64>() / m);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (k, v) in seg.iter().enumerate() {
        let d = k as f64 - mean_k;
        sxy += d * (v - mean_x);
        sxx += d * d;
    }
    let b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    (mean_x - b * mean_k, b)
}

/// The floor: the median of the top half of the spectrum, divided by the median-to-mean
/// ratio of an average of `segments` exponential variables (Wilson-Hilferty: `(1 - 1/9S)^3`,
/// 0.702 for one segment against the exact ln 2 = 0.693).
fn floor_of(psd: &[f64], segments: usize) -> f64 {
    let top = &psd[psd.len() / 2..psd.len() - 1];
    if top.is_empty() {
        return 0.0;
    }
    let mut v = top.to_vec();
    let k = v.len() / 2;
    let median = *v.select_nth_unstable_by(k, f64::total_cmp).1;
    median / (1.0 - 1.0 / (9.0 * segments as f64)).powi(3)
}

/// A moving average over `2 SMOOTH + 1` bins (shorter at the ends).
fn smoothed(psd: &[f64]) -> Vec<f64> {
    let n = psd.len();
    let mut prefix = vec![0.0; n + 1];
    for (k, p) in psd.iter().enumerate() {
        prefix[k + 1] = prefix[k] + p;
    }
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(SMOOTH), (k + SMOOTH + 1).min(n));
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// A slow multi-sine (0.1 to 0.5 Hz) plus white noise of `sd`, 40 s at 1 kHz.
    fn motion(sd: f64, seed: u64) -> Vec<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, sd.max(1e-300)).unwrap();
        (0..40_000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let q: f64 = (1..=5).map(|h| (2.0 * std::f64::consts::PI * 0.1 * h as f64 * t + h as f64).sin() / h as f64).sum();
                q + if sd > 0.0 { noise.sample(&mut rng) } else { 0.0 }
            })
            .collect()
    }

    #[test]
    fn the_floor_reads_the_white_noise_level_and_the_band_ignores_it() {
        for sd in [1e-5, 1e-4, 1e-3] {
            let s = position_spectrum(&motion(sd, 3), 1e-3);
            assert!((s.noise_rms / sd - 1.0).abs() < 0.05, "sd {sd}: floor says {}", s.noise_rms);
            assert!(s.band_hz > 0.4 && s.band_hz < 0.7, "sd {sd}: band {} Hz", s.band_hz);
            // The multi-sine's acceleration energy (1/2 sum (2 pi 0.1 h)^4 / h^2 over h = 1..5)
            // against the floor sd^2 / 500 Hz: f^5 = 5e-4 A / ((2 pi)^4 sd^2 / 500).
            let a: f64 = (1..=5).map(|h| 0.5 * (2.0 * std::f64::consts::PI * 0.1 * h as f64).powi(4) / (h * h) as f64).sum();
            let expect = (5.0 * NOISE_SHARE * a / ((2.0 * std::f64::consts::PI).powi(4) * sd * sd / 500.0)).powf(0.2);
            assert!((s.noise_limited_hz / expect - 1.0).abs() < 0.05, "sd {sd}: noise-limited band {} Hz against {expect}", s.noise_limited_hz);
        }
        // Without noise the band is the motion's too.
        let s = position_spectrum(&motion(0.0, 3), 1e-3);
        assert!(s.band_hz > 0.4 && s.band_hz < 0.7, "noise-free: band {} Hz", s.band_hz);
    }

    #[test]
    fn a_joint_at_rest_under_noise_has_no_band() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let noise = Normal::new(0.0, 1e-4).unwrap();
        let x: Vec<f64> = (0..20_000).map(|_| 0.3 + noise.sample(&mut rng)).collect();
        let s = position_spectrum(&x, 1e-3);
        assert_eq!(s.band_hz, 0.0);
        assert_eq!(s.noise_limited_hz, 0.0);
        assert!((s.noise_rms / 1e-4 - 1.0).abs() < 0.05, "{}", s.noise_rms);
    }
}
