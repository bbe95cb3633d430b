//! Down-sampling after an anti-aliasing low-pass (MATLAB `decimate`), the "parallel
//! decimation" of IDIM-LS when applied to `Y` and to every column of `W` alike.

use super::blocks::{filtfilt_blocks, filtfilt_blocks_into, Fill, Sink};
use super::filtfilt::{check_length, check_lengths, prepare_sos, prepare_tf};
use super::lanes::{filtfilt_lanes, Prepared, Zero};
use super::{cheby1, cheby1_sos, Keep, Padding};
use crate::error::{Error, Result};

/// Which samples are kept after filtering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DecimateOffset {
    /// MATLAB: samples `nbeg, nbeg + r, ...` (1-based), `nbeg = r - (r nout - n)`,
    /// `nout = ceil(n / r)`: the last sample is always kept. The default.
    Matlab,
    /// SciPy: samples `0, r, 2r, ...` (0-based).
    Scipy,
}

/// First kept index (0-based) and number of kept samples.
pub fn decimate_len(n: usize, r: usize, offset: DecimateOffset) -> (usize, usize) {
    let nout = n.div_ceil(r);
    match offset {
        DecimateOffset::Matlab => (r - (r * nout - n) - 1, nout),
        DecimateOffset::Scipy => (0, nout),
    }
}

/// `decimate(x, r)`: Chebyshev type I low-pass of order 8, 0.05 dB ripple, cut-off `0.8/r`
/// (normalised to Nyquist), applied zero-phase, then every `r`-th sample. `r = 1` copies.
pub fn decimate(x: &[f64], r: usize, padding: Padding, offset: DecimateOffset) -> Result<Vec<f64>> {
    if r == 0 {
        return Err(Error::setting("decimate", "the factor must be at least 1"));
    }
    if r == 1 {
        return Ok(x.to_vec());
    }
    let y = decimation_filtfilt(&[x], r, padding)?.pop().expect("one signal");
    let (start, _) = decimate_len(x.len(), r, offset);
    Ok(y[start..].iter().step_by(r).copied().collect())
}

/// Above this factor the decimation filter runs as second-order sections: in transfer-function
/// form its poles, crowded near `z = 1`, leave the unit circle by round-off (max |pole| 1.006
/// at r = 100). Up to it, MATLAB's transfer-function form and digits.
pub const SOS_ABOVE: usize = 13;

/// [`decimate`] of several signals of equal length at once (vectorised across signals).
pub fn decimate_many(xs: &[&[f64]], r: usize, padding: Padding, offset: DecimateOffset) -> Result<Vec<Vec<f64>>> {
    decimate_many_on(xs, r, padding, offset, 1)
}

/// [`decimate_many`] on `threads` threads (0: one per core), the same result bit for bit.
pub fn decimate_many_on(xs: &[&[f64]], r: usize, padding: Padding, offset: DecimateOffset, threads: usize) -> Result<Vec<Vec<f64>>> {
    decimate_many_zeroed_on(xs, &[], r, padding, offset, threads)
}

/// [`decimate_many_on`] of the signals with the samples `zero[s]` marks taken as zeros (a
/// velocity dead band applied at the decimation's input: the same result bit for bit as the
/// signals with those samples set to zero, without a masked copy of each). `zero`: empty, or
/// one optional mask per signal, as long as it.
pub fn decimate_many_zeroed_on(xs: &[&[f64]], zero: Zero, r: usize, padding: Padding, offset: DecimateOffset, threads: usize) -> Result<Vec<Vec<f64>>> {
    if r == 0 {
        return Err(Error::setting("decimate", "the factor must be at least 1"));
    }
    if !zero.is_empty() && (zero.len() != xs.len() || zero.iter().zip(xs).any(|(z, x)| z.is_some_and(|z| z.len() != x.len()))) {
        return Err(Error::setting("decimate", "one mask per signal, as long as it"));
    }
    if r == 1 {
        let kept = |s: usize, x: &[f64]| -> Vec<f64> {
            match zero.get(s).copied().flatten() {
                Some(z) => x.iter().zip(z).map(|(&v, &z)| if z { 0.0 } else { v }).collect(),
                None => x.to_vec(),
            }
        };
        return Ok(xs.iter().enumerate().map(|(s, x)| kept(s, x)).collect());
    }
    let (start, _) = decimate_len(xs.first().map_or(0, |x| x.len()), r, offset);
    decimation_filtfilt_kept(xs, zero, r, padding, Keep { start, step: r }, threads)
}

/// [`decimate_many`] of `count` signals of `n` samples that are never held whole: `fill(range,
/// out)` writes samples `range` of every signal into `out[s]`, about `block` samples at a
/// time, and is called twice per block (once per pass). The same result bit for bit as
/// [`decimate_many`] on the whole signals (see `signal/blocks.rs`), in memory for `count`
/// signals of one block instead of `n` samples.
pub fn decimate_blocks(count: usize, n: usize, r: usize, padding: Padding, offset: DecimateOffset, block: usize, fill: &mut Fill) -> Result<Vec<Vec<f64>>> {
    if count == 0 {
        check_factor(r)?;
        return Ok(Vec::new());
    }
    let (f, pad, keep) = blocked_filter(n, r, padding, offset)?;
    Ok(filtfilt_blocks(&f, count, n, pad, keep, block, fill))
}

/// [`decimate_blocks`] with the decimated samples handed to `sink` one block of time at a
/// time, in reverse order ([`Sink`]): neither the signals nor the results are held whole.
#[allow(clippy::too_many_arguments)]
pub fn decimate_blocks_into(count: usize, n: usize, r: usize, padding: Padding, offset: DecimateOffset, block: usize, fill: &mut Fill, sink: &mut Sink) -> Result<()> {
    if count == 0 {
        return check_factor(r);
    }
    let (f, pad, keep) = blocked_filter(n, r, padding, offset)?;
    filtfilt_blocks_into(&f, count, n, pad, keep, block, fill, sink);
    Ok(())
}

fn check_factor(r: usize) -> Result<()> {
    if r == 0 {
        return Err(Error::setting("decimate", "the factor must be at least 1"));
    }
    Ok(())
}

/// The filter, padding and kept samples of the blocked decimation of `n` samples by `r`.
fn blocked_filter(n: usize, r: usize, padding: Padding, offset: DecimateOffset) -> Result<(Prepared, usize, Keep)> {
    check_factor(r)?;
    let (start, _) = decimate_len(n, r, offset);
    let keep = if r == 1 { Keep::ALL } else { Keep { start, step: r } };
    let (f, pad) = if r == 1 {
        // A pure gain of one, no padding: the blocks are copied through.
        (prepare_tf(&super::TransferFunction { b: vec![1.0], a: vec![1.0] })?, 0)
    } else {
        decimation_filter(r, padding)?
    };
    check_length(n, pad)?;
    Ok((f, pad, keep))
}

/// The anti-aliasing filter of `decimate(x, r)` applied zero-phase (MATLAB's transfer
/// function up to [`SOS_ABOVE`], second-order sections above).
pub fn decimation_filtfilt(xs: &[&[f64]], r: usize, padding: Padding) -> Result<Vec<Vec<f64>>> {
    decimation_filtfilt_kept(xs, &[], r, padding, Keep::ALL, 1)
}

/// [`decimation_filtfilt`] returning only the samples `keep` names.
fn decimation_filtfilt_kept(xs: &[&[f64]], zero: Zero, r: usize, padding: Padding, keep: Keep, threads: usize) -> Result<Vec<Vec<f64>>> {
    let (f, pad) = decimation_filter(r, padding)?;
    check_lengths(xs, pad, keep)?;
    Ok(filtfilt_lanes(&f, xs, zero, pad, keep, threads))
}

/// The anti-aliasing filter of `decimate(x, r)`, prepared for the lanes (the transfer
/// function up to [`SOS_ABOVE`], second-order sections above), and its edge padding.
fn decimation_filter(r: usize, padding: Padding) -> Result<(Prepared, usize)> {
    if r > SOS_ABOVE {
        let sos = cheby1_sos(8, 0.05, 0.8 / r as f64)?;
        Ok((prepare_sos(&sos), padding.len_sos(&sos)))
    } else {
        let tf = cheby1(8, 0.05, 0.8 / r as f64)?;
        Ok((prepare_tf(&tf)?, padding.len(&tf)))
    }
}
