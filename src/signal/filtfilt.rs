//! Zero-phase filtering (forward-backward), with MATLAB's or SciPy's edge handling.

use super::TransferFunction;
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
/// MATLAB and SciPy solve `(I - A') zi = b[1:] - a[1:] b[0]` by LU instead; for the 8th-order
/// Chebyshev filter of `decimate(x, 10)` that system has a condition number near 1e10 and the
/// solve leaves a relative error of about 3e-9 on `zi` (1e-8 of the signal near the edges),
/// different in each LAPACK. The closed form is the exact solution of the same system.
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
    let n = x.len();
    let pad = padding.len(tf);
    if n <= pad {
        return Err(Error::numerical(format!(
            "filtfilt needs more than {pad} samples (the edge padding), got {n}"
        )));
    }
    let mut ext = Vec::with_capacity(n + 2 * pad);
    ext.extend((1..=pad).rev().map(|i| 2.0 * x[0] - x[i]));
    ext.extend_from_slice(x);
    ext.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
    let zi = lfilter_zi(tf)?;
    let mut z: Vec<f64> = zi.iter().map(|v| v * ext[0]).collect();
    lfilter(tf, &mut ext, &mut z);
    ext.reverse();
    let mut z: Vec<f64> = zi.iter().map(|v| v * ext[0]).collect();
    lfilter(tf, &mut ext, &mut z);
    ext.reverse();
    Ok(ext[pad..pad + n].to_vec())
}
