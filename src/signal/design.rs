//! Digital IIR low-pass designs: analog prototype, frequency pre-warping, bilinear
//! transform (as MATLAB's `butter`/`cheby1` and SciPy's `signal.butter`/`signal.cheby1`).

use crate::error::{Error, Result};
use nalgebra::Complex;
use std::f64::consts::PI;

/// A digital filter `b(z) / a(z)` with `a[0] = 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct TransferFunction {
    pub b: Vec<f64>,
    pub a: Vec<f64>,
}

impl TransferFunction {
    /// `max(len(a), len(b))`, MATLAB's `nfilt`.
    pub fn nfilt(&self) -> usize {
        self.a.len().max(self.b.len())
    }
    /// Magnitude of the frequency response at normalised frequency `w` (1 = Nyquist).
    pub fn magnitude(&self, w: f64) -> f64 {
        let z = Complex::from_polar(1.0, -PI * w);
        let eval = |c: &[f64]| c.iter().rev().fold(Complex::new(0.0, 0.0), |acc, &x| acc * z + x);
        (eval(&self.b) / eval(&self.a)).norm()
    }
}

fn check(order: usize, wn: f64) -> Result<()> {
    if order == 0 || order > 20 {
        return Err(Error::setting("order", format!("{order}: expected 1..=20")));
    }
    if !(wn > 0.0 && wn < 1.0) {
        return Err(Error::setting(
            "cut-off",
            format!("normalised cut-off {wn} must be inside (0, 1) (1 = Nyquist frequency)"),
        ));
    }
    Ok(())
}

/// Polynomial coefficients (highest power first) with the given roots; real part.
fn poly(roots: &[Complex<f64>]) -> Vec<f64> {
    let mut c = vec![Complex::new(1.0, 0.0)];
    for r in roots {
        let mut next = vec![Complex::new(0.0, 0.0); c.len() + 1];
        for (i, ci) in c.iter().enumerate() {
            next[i] += ci;
            next[i + 1] -= ci * r;
        }
        c = next;
    }
    c.into_iter().map(|x| x.re).collect()
}

/// Low-pass from analog prototype poles (no finite zeros) and gain, cut-off `wn`.
fn lowpass_from_prototype(poles: Vec<Complex<f64>>, gain: f64, wn: f64) -> TransferFunction {
    let fs = 2.0;
    let warped = 2.0 * fs * (PI * wn / fs).tan();
    let degree = poles.len();
    let p: Vec<Complex<f64>> = poles.iter().map(|p| p * warped).collect();
    let k = gain * warped.powi(degree as i32);
    // Bilinear transform: s = 2 fs (z - 1) / (z + 1); zeros at infinity go to z = -1.
    let fs2 = 2.0 * fs;
    let pd: Vec<Complex<f64>> = p.iter().map(|p| (p + fs2) / (-p + fs2)).collect();
    let zd = vec![Complex::new(-1.0, 0.0); degree];
    let denom = p.iter().fold(Complex::new(1.0, 0.0), |acc, p| acc * (-p + fs2));
    let kd = k * (Complex::new(1.0, 0.0) / denom).re;
    let b = poly(&zd).into_iter().map(|c| c * kd).collect();
    let a = poly(&pd);
    TransferFunction { b, a }
}

/// A second-order section `[b0, b1, b2, 1, a1, a2]` (a first-order one has b2 = a2 = 0).
pub type Biquad = [f64; 6];

/// Butterworth low-pass as second-order sections, each of unit gain at DC (SciPy's
/// `butter(..., output='sos')` up to the gain split): the same transfer function as
/// [`butter`], better conditioned for low cut-offs.
pub fn butter_sos(order: usize, wn: f64) -> Result<Vec<Biquad>> {
    check(order, wn)?;
    let n = order as f64;
    let fs2 = 4.0;
    let warped = fs2 * (PI * wn / 2.0).tan();
    let mut sections = Vec::new();
    // Prototype poles in conjugate pairs (k, order - 1 - k), then the real one (odd order).
    for k in 0..order / 2 {
        let m = -(order as f64) + 1.0 + 2.0 * k as f64;
        let p = -Complex::from_polar(1.0, PI * m / (2.0 * n)) * warped;
        let pd = (p + fs2) / (-p + fs2);
        let (a1, a2) = (-2.0 * pd.re, pd.norm_sqr());
        let g = (1.0 + a1 + a2) / 4.0;
        sections.push([g, 2.0 * g, g, 1.0, a1, a2]);
    }
    if order % 2 == 1 {
        let p = -warped;
        let pd = (p + fs2) / (-p + fs2);
        let g = (1.0 - pd) / 2.0;
        sections.push([g, g, 0.0, 1.0, -pd, 0.0]);
    }
    Ok(sections)
}

/// Butterworth low-pass of `order`, cut-off `wn` normalised to the Nyquist frequency.
pub fn butter(order: usize, wn: f64) -> Result<TransferFunction> {
    check(order, wn)?;
    let n = order as f64;
    let poles = (0..order)
        .map(|k| {
            let m = -(order as f64) + 1.0 + 2.0 * k as f64;
            -Complex::from_polar(1.0, PI * m / (2.0 * n))
        })
        .collect();
    Ok(lowpass_from_prototype(poles, 1.0, wn))
}

/// Second-order sections of a low-pass from analog prototype `poles` (no finite zeros),
/// cut-off `wn`, DC gain `dc`: each section of unit DC gain, `dc` in the first. Conjugate
/// poles pair into a section, a real pole makes a first-order one.
fn sos_from_prototype(poles: &[Complex<f64>], dc: f64, wn: f64) -> Vec<Biquad> {
    let fs2 = 4.0;
    let warped = fs2 * (PI * wn / 2.0).tan();
    let digital = |p: &Complex<f64>| (p * warped + fs2) / (-(p * warped) + fs2);
    let mut sections = Vec::new();
    for p in poles.iter().filter(|p| p.im > 1e-12) {
        let pd = digital(p);
        let (a1, a2) = (-2.0 * pd.re, pd.norm_sqr());
        let g = (1.0 + a1 + a2) / 4.0;
        sections.push([g, 2.0 * g, g, 1.0, a1, a2]);
    }
    for p in poles.iter().filter(|p| p.im.abs() <= 1e-12) {
        let pd = digital(p).re;
        let g = (1.0 - pd) / 2.0;
        sections.push([g, g, 0.0, 1.0, -pd, 0.0]);
    }
    if let Some(first) = sections.first_mut() {
        for c in first.iter_mut().take(3) {
            *c *= dc;
        }
    }
    sections
}

/// The analog Chebyshev type I prototype of `order` and pass-band ripple `rp` dB: its
/// poles and its ripple factor `eps`.
fn cheby1_prototype(order: usize, rp: f64) -> Result<(Vec<Complex<f64>>, f64)> {
    if !(rp > 0.0 && rp.is_finite()) {
        return Err(Error::setting("ripple", format!("{rp} dB must be positive")));
    }
    let n = order as f64;
    let eps = (10f64.powf(0.1 * rp) - 1.0).sqrt();
    let mu = (1.0 / eps).asinh() / n;
    let poles = (0..order).map(|k| -(Complex::new(mu, PI * (-n + 1.0 + 2.0 * k as f64) / (2.0 * n))).sinh()).collect();
    Ok((poles, eps))
}

/// [`cheby1`] as second-order sections (stable at any cut-off, where the transfer function's
/// coefficients lose the poles near `z = 1` to round-off).
pub fn cheby1_sos(order: usize, rp: f64, wn: f64) -> Result<Vec<Biquad>> {
    check(order, wn)?;
    let (poles, eps) = cheby1_prototype(order, rp)?;
    let dc = if order % 2 == 0 { 1.0 / (1.0 + eps * eps).sqrt() } else { 1.0 };
    Ok(sos_from_prototype(&poles, dc, wn))
}

/// Chebyshev type I low-pass of `order`, pass-band ripple `rp` dB, cut-off `wn` (the edge of
/// the pass band, normalised to Nyquist).
pub fn cheby1(order: usize, rp: f64, wn: f64) -> Result<TransferFunction> {
    check(order, wn)?;
    let (poles, eps) = cheby1_prototype(order, rp)?;
    let mut k = poles.iter().fold(Complex::new(1.0, 0.0), |acc, p| acc * (-p)).re;
    if order % 2 == 0 {
        k /= (1.0 + eps * eps).sqrt();
    }
    Ok(lowpass_from_prototype(poles, k, wn))
}
