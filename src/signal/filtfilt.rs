//! Zero-phase filtering (forward-backward), with MATLAB's or SciPy's edge handling.

use super::lanes::{filtfilt_lanes, Keep, Prepared};
use super::{Biquad, TransferFunction};
use crate::error::{Error, Result};

/// Length of the odd reflection added at each end before filtering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Padding {
    /// MATLAB `filtfilt`: `3 * (nfilt - 1)` samples (the default).
    Matlab,
    /// SciPy `filtfilt` default: `3 * nfilt` samples.
    Scipy,
}

impl Padding {
    pub fn len(self, tf: &TransferFunction) -> usize {
        match self {
            Padding::Matlab => 3 * (tf.nfilt() - 1),
            Padding::Scipy => 3 * tf.nfilt(),
        }
    }

    /// The padding of a cascade of sections (`nfilt = 2 sections + 1`).
    pub fn len_sos(self, sections: &[Biquad]) -> usize {
        let nfilt = 2 * sections.len() + 1;
        match self {
            Padding::Matlab => 3 * (nfilt - 1),
            Padding::Scipy => 3 * nfilt,
        }
    }
}

/// Direct form II transposed filter (MATLAB `filter`) with initial state `zi`
/// (length `nfilt - 1`), in place.
pub fn lfilter(tf: &TransferFunction, x: &mut [f64], zi: &mut [f64]) {
    let nf = tf.nfilt();
    let coef = |c: &[f64], i: usize| c.get(i).copied().unwrap_or(0.0);
    let a0 = tf.a[0];
    let b: Vec<f64> = (0..nf).map(|i| coef(&tf.b, i) / a0).collect();
    let a: Vec<f64> = (0..nf).map(|i| coef(&tf.a, i) / a0).collect();
    let m = nf - 1;
    // The operation order of SciPy's `lfilter` C loop, so that results agree to round-off
    // even for the ill-conditioned decimation filter (which amplifies rounding differences).
    for v in x.iter_mut() {
        let xi = *v;
        if m == 0 {
            *v = xi * b[0];
            continue;
        }
        let y = zi[0] + b[0] * xi;
        for i in 0..m - 1 {
            zi[i] = zi[i + 1] + xi * b[i + 1] - y * a[i + 1];
        }
        zi[m - 1] = xi * b[m] - y * a[m];
        *v = y;
    }
}

/// Steady-state initial conditions for a unit step (what MATLAB's filtfilt and SciPy's
/// `lfilter_zi` compute), in closed form: `z_i = sum_{k>i} (b_k - G a_k)`, `G = sum b / sum a`.
///
/// MATLAB and SciPy solve `(I - A') zi = b[1:] - a[1:] b[0]` by LU instead, which is
/// ill-conditioned for the decimation filter; the closed form is the exact solution of the
/// same system (NOTES.md, "`filtfilt` steady state in closed form").
pub fn lfilter_zi(tf: &TransferFunction) -> Result<Vec<f64>> {
    let nf = tf.nfilt();
    let coef = |c: &[f64], i: usize| c.get(i).copied().unwrap_or(0.0) / tf.a[0];
    let sa: f64 = (0..nf).map(|i| coef(&tf.a, i)).sum();
    if sa.abs() < 1e-300 {
        return Err(Error::numerical("filter steady state undefined (a pole at z = 1)"));
    }
    let g = (0..nf).map(|i| coef(&tf.b, i)).sum::<f64>() / sa;
    let mut zi = vec![0.0; nf - 1];
    let mut acc = 0.0;
    for i in (0..nf - 1).rev() {
        acc += coef(&tf.b, i + 1) - g * coef(&tf.a, i + 1);
        zi[i] = acc;
    }
    Ok(zi)
}

/// Zero-phase filtering: odd reflection of `padding` length at both ends, forward pass from
/// `zi * x_ext[0]`, backward pass from `zi * y[end]`, reflection removed.
pub fn filtfilt(tf: &TransferFunction, x: &[f64], padding: Padding) -> Result<Vec<f64>> {
    Ok(filtfilt_many(tf, &[x], padding)?.pop().expect("one signal in, one out"))
}

/// `filtfilt` of several signals of equal length (the columns of an observation matrix in
/// parallel decimation), bit-identical to calling [`filtfilt`] on each.
pub fn filtfilt_many(tf: &TransferFunction, xs: &[&[f64]], padding: Padding) -> Result<Vec<Vec<f64>>> {
    filtfilt_many_kept(tf, xs, padding, Keep::ALL, 1)
}

/// [`filtfilt_many`] returning only the samples `keep` names, the signals shared among
/// `threads` threads (0: one per core; the same result whatever the count).
pub fn filtfilt_many_kept(tf: &TransferFunction, xs: &[&[f64]], padding: Padding, keep: Keep, threads: usize) -> Result<Vec<Vec<f64>>> {
    let pad = padding.len(tf);
    check_lengths(xs, pad, keep)?;
    Ok(filtfilt_lanes(&prepare_tf(tf)?, xs, &[], pad, keep, threads))
}

/// Equal lengths, longer than the padding; a step of at least one.
pub(super) fn check_lengths(xs: &[&[f64]], pad: usize, keep: Keep) -> Result<()> {
    let n = xs.first().map_or(pad + 1, |x| x.len());
    if xs.iter().any(|x| x.len() != n) {
        return Err(Error::numerical("filtfilt: signals of different lengths"));
    }
    check_length(n, pad)?;
    if keep.step == 0 {
        return Err(Error::numerical("filtfilt: a step of 0 between kept samples"));
    }
    Ok(())
}

/// A signal of `n` samples is longer than the padding `pad`.
pub(super) fn check_length(n: usize, pad: usize) -> Result<()> {
    if n <= pad {
        return Err(Error::numerical(format!("filtfilt needs more than {pad} samples (the edge padding), got {n}")));
    }
    Ok(())
}

/// The transfer function normalised by `a0`, both polynomials to the same length, with its
/// steady state.
pub(super) fn prepare_tf(tf: &TransferFunction) -> Result<Prepared> {
    let nf = tf.nfilt();
    let coef = |c: &[f64], i: usize| c.get(i).copied().unwrap_or(0.0) / tf.a[0];
    Ok(Prepared::Tf { b: (0..nf).map(|i| coef(&tf.b, i)).collect(), a: (0..nf).map(|i| coef(&tf.a, i)).collect(), zi: lfilter_zi(tf)? })
}

/// The sections normalised by `a0`, each with its steady state per unit input and the level
/// reaching it (the product of the earlier sections' DC gains).
pub(super) fn prepare_sos(sections: &[Biquad]) -> Prepared {
    let sec: Vec<Biquad> = sections.iter().map(|q| [q[0] / q[3], q[1] / q[3], q[2] / q[3], 1.0, q[4] / q[3], q[5] / q[3]]).collect();
    let zi: Vec<[f64; 2]> = sec.iter().map(|&[b0, b1, b2, _, a1, a2]| {
        let g = (b0 + b1 + b2) / (1.0 + a1 + a2);
        [b1 + b2 - g * (a1 + a2), b2 - g * a2]
    }).collect();
    let level: Vec<f64> = (0..sec.len()).map(|k| sec[..k].iter().map(|q| (q[0] + q[1] + q[2]) / (1.0 + q[4] + q[5])).product()).collect();
    Prepared::Sos { sections: sec, zi, level }
}

/// The impulse response of a cascade of sections from rest, `len` samples (every section at
/// each sample, as the filtering passes run them).
pub fn sos_impulse_response(sections: &[Biquad], len: usize) -> Vec<f64> {
    super::lanes::impulse_response(&prepare_sos(sections), len)
}

/// Zero-phase filtering through second-order sections (SciPy's `sosfiltfilt`): odd reflection
/// of `3 (nfilt - 1)` samples (`Padding::Matlab`, `nfilt = 2 sections + 1`) or `3 nfilt`, each
/// pass through the cascade from its steady state for the first sample. Signals of equal
/// length, side by side.
pub fn sosfiltfilt_many(sections: &[Biquad], xs: &[&[f64]], padding: Padding) -> Result<Vec<Vec<f64>>> {
    sosfiltfilt_many_kept(sections, xs, padding, Keep::ALL, 1)
}

/// [`sosfiltfilt_many`] returning only the samples `keep` names (threads as in
/// [`filtfilt_many_kept`]).
pub fn sosfiltfilt_many_kept(sections: &[Biquad], xs: &[&[f64]], padding: Padding, keep: Keep, threads: usize) -> Result<Vec<Vec<f64>>> {
    let pad = padding.len_sos(sections);
    check_lengths(xs, pad, keep)?;
    Ok(filtfilt_lanes(&prepare_sos(sections), xs, &[], pad, keep, threads))
}

