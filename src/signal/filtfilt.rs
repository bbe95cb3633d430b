//! Zero-phase filtering (forward-backward), with MATLAB's or SciPy's edge handling.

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

/// Lanes filtered together by [`filtfilt_many`]: independent recursions side by side, so
/// the compiler can vectorise them.
const LANES: usize = 4;

/// Up to [`LANES`] signals of `n` samples into the interleaved lanes of `ext` (`n + 2 pad`),
/// each extended at both ends by its odd reflection about the end sample (MATLAB's and
/// SciPy's `filtfilt` padding).
fn extend_lanes(ext: &mut [[f64; LANES]], chunk: &[&[f64]], pad: usize) {
    for (lane, x) in chunk.iter().enumerate() {
        let n = x.len();
        for i in 0..pad {
            ext[i][lane] = 2.0 * x[0] - x[pad - i];
            ext[pad + n + i][lane] = 2.0 * x[n - 1] - x[n - 2 - i];
        }
        for k in 0..n {
            ext[pad + k][lane] = x[k];
        }
    }
}

/// `filtfilt` of several signals of equal length (the columns of an observation matrix in
/// parallel decimation), bit-identical to calling [`filtfilt`] on each.
pub fn filtfilt_many(tf: &TransferFunction, xs: &[&[f64]], padding: Padding) -> Result<Vec<Vec<f64>>> {
    let Some(first) = xs.first() else { return Ok(Vec::new()) };
    let n = first.len();
    if xs.iter().any(|x| x.len() != n) {
        return Err(Error::numerical("filtfilt_many: signals of different lengths"));
    }
    let pad = padding.len(tf);
    if n <= pad {
        return Err(Error::numerical(format!("filtfilt needs more than {pad} samples (the edge padding), got {n}")));
    }
    let nf = tf.nfilt();
    let m = nf - 1;
    let coef = |c: &[f64], i: usize| c.get(i).copied().unwrap_or(0.0) / tf.a[0];
    let b: Vec<f64> = (0..nf).map(|i| coef(&tf.b, i)).collect();
    let a: Vec<f64> = (0..nf).map(|i| coef(&tf.a, i)).collect();
    let zi = lfilter_zi(tf)?;
    let len = n + 2 * pad;
    let mut out = Vec::with_capacity(xs.len());
    let mut ext = vec![[0.0f64; LANES]; len];
    let mut z = vec![[0.0f64; LANES]; m.max(1)];
    for chunk in xs.chunks(LANES) {
        extend_lanes(&mut ext, chunk, pad);
        for pass in 0..2 {
            let start = if pass == 0 { 0 } else { len - 1 };
            let x0 = ext[start];
            let init = |i: usize| std::array::from_fn(|l| zi[i] * x0[l]);
            let rev = pass == 1;
            match m {
                4 => df2t_fixed::<4>(&mut ext, &b, &a, std::array::from_fn(init), rev),
                6 => df2t_fixed::<6>(&mut ext, &b, &a, std::array::from_fn(init), rev),
                8 => df2t_fixed::<8>(&mut ext, &b, &a, std::array::from_fn(init), rev),
                _ => {
                    for i in 0..m {
                        z[i] = init(i);
                    }
                    df2t(&mut ext, &b, &a, &mut z[..m], rev);
                }
            }
        }
        out.extend((0..chunk.len()).map(|lane| (0..n).map(|k| ext[pad + k][lane]).collect::<Vec<f64>>()));
    }
    Ok(out)
}

/// [`df2t`] for a state of `M` entries known at compile time: the state stays in registers
/// and the loops unroll (the same operations in the same order, so bit-identical).
fn df2t_fixed<const M: usize>(ext: &mut [[f64; LANES]], b: &[f64], a: &[f64], mut z: [[f64; LANES]; M], reverse: bool) {
    let b0 = b[0];
    let bs: [f64; M] = std::array::from_fn(|i| b[i + 1]);
    let as_: [f64; M] = std::array::from_fn(|i| a[i + 1]);
    #[inline(always)]
    fn step<const M: usize>(z: &mut [[f64; LANES]; M], v: &mut [f64; LANES], b0: f64, bs: &[f64; M], as_: &[f64; M]) {
        let xi = *v;
        let y: [f64; LANES] = std::array::from_fn(|l| z[0][l] + b0 * xi[l]);
        for i in 0..M - 1 {
            for l in 0..LANES {
                z[i][l] = z[i + 1][l] + xi[l] * bs[i] - y[l] * as_[i];
            }
        }
        for l in 0..LANES {
            z[M - 1][l] = xi[l] * bs[M - 1] - y[l] * as_[M - 1];
        }
        *v = y;
    }
    if reverse {
        for v in ext.iter_mut().rev() {
            step(&mut z, v, b0, &bs, &as_);
        }
    } else {
        for v in ext.iter_mut() {
            step(&mut z, v, b0, &bs, &as_);
        }
    }
}

/// One DF2T pass over interleaved lanes (SciPy's operation order, as in [`lfilter`]). The
/// state is a fixed-size array for the common orders, so that it stays in registers and the
/// loops unroll, or a slice for any other order.
fn df2t<Z: AsMut<[[f64; LANES]]>>(ext: &mut [[f64; LANES]], b: &[f64], a: &[f64], mut state: Z, reverse: bool) {
    let z = state.as_mut();
    let m = z.len();
    let mut step = |v: &mut [f64; LANES]| {
        let xi = *v;
        if m == 0 {
            *v = std::array::from_fn(|l| xi[l] * b[0]);
            return;
        }
        let y: [f64; LANES] = std::array::from_fn(|l| z[0][l] + b[0] * xi[l]);
        for i in 0..m - 1 {
            for l in 0..LANES {
                z[i][l] = z[i + 1][l] + xi[l] * b[i + 1] - y[l] * a[i + 1];
            }
        }
        for l in 0..LANES {
            z[m - 1][l] = xi[l] * b[m] - y[l] * a[m];
        }
        *v = y;
    };
    if reverse {
        ext.iter_mut().rev().for_each(&mut step);
    } else {
        ext.iter_mut().for_each(&mut step);
    }
}

/// Zero-phase filtering through second-order sections (SciPy's `sosfiltfilt`): odd reflection
/// of `3 (nfilt - 1)` samples (`Padding::Matlab`, `nfilt = 2 sections + 1`) or `3 nfilt`, each
/// pass through the cascade from its steady state for the first sample. Signals of equal
/// length, four at a time side by side.
pub fn sosfiltfilt_many(sections: &[Biquad], xs: &[&[f64]], padding: Padding) -> Result<Vec<Vec<f64>>> {
    let Some(first) = xs.first() else { return Ok(Vec::new()) };
    let n = first.len();
    if xs.iter().any(|x| x.len() != n) {
        return Err(Error::numerical("sosfiltfilt_many: signals of different lengths"));
    }
    let nfilt = 2 * sections.len() + 1;
    let pad = match padding {
        Padding::Matlab => 3 * (nfilt - 1),
        Padding::Scipy => 3 * nfilt,
    };
    if n <= pad {
        return Err(Error::numerical(format!("filtfilt needs more than {pad} samples (the edge padding), got {n}")));
    }
    let sec: Vec<Biquad> = sections.iter().map(|q| [q[0] / q[3], q[1] / q[3], q[2] / q[3], 1.0, q[4] / q[3], q[5] / q[3]]).collect();
    // Steady state per unit input of each section, and the level reaching it.
    let zi: Vec<[f64; 2]> = sec.iter().map(|&[b0, b1, b2, _, a1, a2]| {
        let g = (b0 + b1 + b2) / (1.0 + a1 + a2);
        [b1 + b2 - g * (a1 + a2), b2 - g * a2]
    }).collect();
    let level: Vec<f64> = (0..sec.len()).map(|k| sec[..k].iter().map(|q| (q[0] + q[1] + q[2]) / (1.0 + q[4] + q[5])).product()).collect();
    let len = n + 2 * pad;
    let mut out = Vec::with_capacity(xs.len());
    let mut ext = vec![[0.0f64; LANES]; len];
    for chunk in xs.chunks(LANES) {
        extend_lanes(&mut ext, chunk, pad);
        for pass in 0..2 {
            let x0 = if pass == 0 { ext[0] } else { ext[len - 1] };
            for (k, q) in sec.iter().enumerate() {
                let z: [[f64; LANES]; 2] = [std::array::from_fn(|l| zi[k][0] * level[k] * x0[l]), std::array::from_fn(|l| zi[k][1] * level[k] * x0[l])];
                section_pass(&mut ext, q, z, pass == 1);
            }
        }
        out.extend((0..chunk.len()).map(|lane| (0..n).map(|k| ext[pad + k][lane]).collect::<Vec<f64>>()));
    }
    Ok(out)
}

/// One second-order section over interleaved lanes, direct form II transposed.
fn section_pass(ext: &mut [[f64; LANES]], q: &Biquad, mut z: [[f64; LANES]; 2], reverse: bool) {
    let [b0, b1, b2, _, a1, a2] = *q;
    let mut step = |v: &mut [f64; LANES]| {
        for l in 0..LANES {
            let xi = v[l];
            let y = z[0][l] + b0 * xi;
            z[0][l] = z[1][l] + xi * b1 - y * a1;
            z[1][l] = xi * b2 - y * a2;
            v[l] = y;
        }
    };
    if reverse {
        for v in ext.iter_mut().rev() {
            step(v);
        }
    } else {
        for v in ext.iter_mut() {
            step(v);
        }
    }
}
