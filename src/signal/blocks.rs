//! Zero-phase filtering of signals too long to hold at once (the regressor series of an
//! hour-long log), produced block by block of time by the caller, with the same result bit
//! for bit as filtering them whole ([`filtfilt_lanes`](super::lanes::filtfilt_lanes)).
//!
//! The forward pass runs over the blocks in order and keeps only its state at each block's
//! start. The backward pass runs over the blocks in reverse: each block is produced again,
//! filtered forward from its saved state (the same values as the first time), then backward
//! with the state carried from the block after it. Every sample goes through the operations
//! of the whole-signal passes in the same order, so nothing is approximated; the price is
//! producing each block twice.

use super::lanes::{Keep, Lanes, Portable, Prepared, State};
use std::ops::Range;

/// Where the signals come from: `fill(range, out)` writes samples `range` of every signal
/// `s` into `out[s]`, which is `range.len()` long.
pub type Fill<'a> = dyn FnMut(Range<usize>, &mut [Vec<f64>]) + 'a;

/// Where the results go: `sink(kept, out)` receives the kept samples `kept` (indices among
/// the kept ones) of every signal `s` in `out[s]`, one block of time at a time, the blocks in
/// reverse order (the backward pass's).
pub type Sink<'a> = dyn FnMut(Range<usize>, &[Vec<f64>]) + 'a;

/// The blocks of samples `0..n`: `block` long (at least `pad + 1`), the last one at least
/// `pad + 1` long too (a shorter tail joins the block before it), so that the reflections at
/// both ends of the signal fall inside the first and the last block.
fn blocks(n: usize, pad: usize, block: usize) -> Vec<Range<usize>> {
    let b = block.max(pad + 1);
    let mut out: Vec<Range<usize>> = (0..n).step_by(b).map(|s| s..(s + b).min(n)).collect();
    if out.len() > 1 && out.last().is_some_and(|r| r.len() < pad + 1) {
        let tail = out.pop().expect("more than one block");
        out.last_mut().expect("a block before the tail").end = tail.end;
    }
    out
}

/// `count` signals of `n > pad` samples filtered forward then backward (extended by `pad` at
/// both ends), the samples `keep` names returned, the signals produced `block` samples at a
/// time by `fill`. At the widest lane count the machine runs.
pub(super) fn filtfilt_blocks(f: &Prepared, count: usize, n: usize, pad: usize, keep: Keep, block: usize, fill: &mut Fill) -> Vec<Vec<f64>> {
    let mut out = vec![vec![0.0; keep.count(n)]; count];
    filtfilt_blocks_into(f, count, n, pad, keep, block, fill, &mut |at, part| {
        for (o, p) in out.iter_mut().zip(part) {
            o[at.clone()].copy_from_slice(p);
        }
    });
    out
}

/// [`filtfilt_blocks`] with the results handed to `sink` block by block, never held whole.
#[allow(clippy::too_many_arguments)]
pub(super) fn filtfilt_blocks_into(f: &Prepared, count: usize, n: usize, pad: usize, keep: Keep, block: usize, fill: &mut Fill, sink: &mut Sink) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has just been found to support AVX-512F.
            return unsafe { run_avx512(f, count, n, pad, keep, block, fill, sink) };
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has just been found to support AVX2.
            return unsafe { run_avx2(f, count, n, pad, keep, block, fill, sink) };
        }
    }
    run::<4, Portable<4>>(f, count, n, pad, keep, block, fill, sink)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[allow(clippy::too_many_arguments)]
unsafe fn run_avx512(f: &Prepared, count: usize, n: usize, pad: usize, keep: Keep, block: usize, fill: &mut Fill, sink: &mut Sink) {
    run::<8, super::lanes::x86::Avx512>(f, count, n, pad, keep, block, fill, sink)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn run_avx2(f: &Prepared, count: usize, n: usize, pad: usize, keep: Keep, block: usize, fill: &mut Fill, sink: &mut Sink) {
    run::<4, super::lanes::x86::Avx2>(f, count, n, pad, keep, block, fill, sink)
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn run<const L: usize, V: Lanes<L>>(f: &Prepared, count: usize, n: usize, pad: usize, keep: Keep, block: usize, fill: &mut Fill, sink: &mut Sink) {
    let spans = blocks(n, pad, block);
    let groups = count.div_ceil(L);
    let longest = spans.iter().map(|r| r.len()).max().unwrap_or(0);
    let mut x: Vec<Vec<f64>> = vec![Vec::with_capacity(longest); count];
    let mut ext = vec![[0.0f64; L]; longest + 2 * pad];
    let mut produce = |r: &Range<usize>, x: &mut Vec<Vec<f64>>| {
        for s in x.iter_mut() {
            s.resize(r.len(), 0.0);
        }
        fill(r.clone(), x);
    };
    // Forward: the state of every group of lanes at each block's start.
    let mut starts: Vec<Vec<State<L>>> = Vec::with_capacity(spans.len());
    let mut states: Vec<State<L>> = Vec::with_capacity(groups);
    for (k, r) in spans.iter().enumerate() {
        produce(r, &mut x);
        let last = k + 1 == spans.len();
        let mut at_start = Vec::with_capacity(groups);
        for g in 0..groups {
            let e = extend_block(&mut ext, &x[g * L..((g + 1) * L).min(count)], n, pad, r, k == 0, last);
            if k == 0 {
                states.push(State::initial(f, ext[0]));
            }
            at_start.push(states[g].clone());
            if !last {
                // The last block's forward pass runs in the backward sweep only.
                states[g].advance::<V>(f, &mut ext[..e], false);
            }
        }
        starts.push(at_start);
    }
    let kept = keep.count(n);
    let mut out: Vec<Vec<f64>> = vec![Vec::new(); count];
    let mut back: Vec<Option<State<L>>> = vec![None; groups];
    for (k, r) in spans.iter().enumerate().rev() {
        produce(r, &mut x);
        let last = k + 1 == spans.len();
        let e0 = if k == 0 { 0 } else { pad + r.start };
        // Kept samples of this block: sample s at index pad + s - e0.
        let first = if r.start > keep.start { (r.start - keep.start).div_ceil(keep.step) } else { 0 };
        let end = (first..kept).take_while(|i| keep.start + i * keep.step < r.end).last().map_or(first, |i| i + 1);
        for o in out.iter_mut() {
            o.resize(end - first, 0.0);
        }
        for g in 0..groups {
            let chunk = &x[g * L..((g + 1) * L).min(count)];
            let e = extend_block(&mut ext, chunk, n, pad, r, k == 0, last);
            let mut st = starts[k][g].clone();
            st.advance::<V>(f, &mut ext[..e], false);
            let b = back[g].get_or_insert_with(|| State::initial(f, ext[e - 1]));
            b.advance::<V>(f, &mut ext[..e], true);
            for i in first..end {
                let at = pad + keep.start + i * keep.step - e0;
                for (lane, o) in out[g * L..g * L + chunk.len()].iter_mut().enumerate() {
                    o[i - first] = ext[at][lane];
                }
            }
        }
        sink(first..end, &out);
    }
}

/// Samples `r` of up to `L` signals (`chunk[s]` holds samples `r` of signal `s`) into the
/// interleaved lanes of `ext`, with the odd reflection of `pad` samples about the first
/// sample before them when `first`, and about the last one after them when `last` (the
/// operations of the whole-signal extension). Returns the number of samples written.
#[inline(always)]
fn extend_block<const L: usize>(ext: &mut [[f64; L]], chunk: &[Vec<f64>], n: usize, pad: usize, r: &Range<usize>, first: bool, last: bool) -> usize {
    let mut e = 0;
    if first {
        for k in 0..pad {
            for (lane, x) in chunk.iter().enumerate() {
                ext[k][lane] = 2.0 * x[0] - x[pad - k];
            }
        }
        e = pad;
    }
    for s in 0..r.len() {
        for (lane, x) in chunk.iter().enumerate() {
            ext[e + s][lane] = x[s];
        }
    }
    e += r.len();
    if last && pad > 0 {
        let (end, before) = (n - 1 - r.start, n - 2 - r.start);
        for i in 0..pad {
            for (lane, x) in chunk.iter().enumerate() {
                ext[e + i][lane] = 2.0 * x[end] - x[before - i];
            }
        }
        e += pad;
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::{decimate_blocks, decimate_blocks_into, decimate_many, DecimateOffset, Padding};

    fn signals(count: usize, n: usize) -> Vec<Vec<f64>> {
        (0..count).map(|s| (0..n).map(|k| ((k * (s + 3)) as f64 * 0.0137).sin() + 0.3 * ((k * 7 + s * 11) as f64 * 0.71).cos() + s as f64).collect()).collect()
    }

    #[test]
    fn blocks_cover_the_samples_with_both_reflections_inside_the_end_blocks() {
        assert_eq!(blocks(100, 24, 30), vec![0..30, 30..60, 60..100]);
        assert_eq!(blocks(100, 24, 10), vec![0..25, 25..50, 50..75, 75..100]);
        assert_eq!(blocks(100, 24, 1000), vec![0..100]);
        assert_eq!(blocks(120, 24, 25), vec![0..25, 25..50, 50..75, 75..120]);
    }

    /// The blocked passes give the whole-signal result bit for bit: transfer-function and
    /// section forms, both paddings and offsets, blocks shorter than the padding, a short
    /// tail, one block, signal counts that leave lanes unused, and no decimation.
    #[test]
    fn blocked_decimation_has_the_bits_of_the_whole_signal_one() {
        let n = 1000;
        for count in [1, 5, 9] {
            let xs = signals(count, n);
            let refs: Vec<&[f64]> = xs.iter().map(|x| x.as_slice()).collect();
            for r in [1, 4, 13, 20] {
                for (padding, offset) in [(Padding::Matlab, DecimateOffset::Matlab), (Padding::Scipy, DecimateOffset::Scipy)] {
                    let whole = decimate_many(&refs, r, padding, offset).unwrap();
                    for block in [1, 64, 333, 999, 5000] {
                        let mut calls = 0;
                        let mut fill = |range: Range<usize>, out: &mut [Vec<f64>]| {
                            calls += 1;
                            for (o, x) in out.iter_mut().zip(&xs) {
                                o.copy_from_slice(&x[range.clone()]);
                            }
                        };
                        let got = decimate_blocks(count, n, r, padding, offset, block, &mut fill).unwrap();
                        assert_eq!(got.len(), count);
                        for (g, w) in got.iter().zip(&whole) {
                            assert_eq!(g.len(), w.len(), "r {r} block {block}");
                            assert!(g.iter().zip(w).all(|(a, b)| a.to_bits() == b.to_bits()), "r {r} block {block} {padding:?}: {g:?} vs {w:?}");
                        }
                        assert!(calls >= 2 && calls % 2 == 0, "every block produced twice: {calls} calls");
                        // Handed out block by block, in reverse, each kept sample once.
                        let mut parts: Vec<Range<usize>> = Vec::new();
                        let mut assembled = vec![vec![f64::NAN; whole[0].len()]; count];
                        let mut sink = |at: Range<usize>, part: &[Vec<f64>]| {
                            parts.push(at.clone());
                            for (a, p) in assembled.iter_mut().zip(part) {
                                assert_eq!(p.len(), at.len());
                                a[at.clone()].copy_from_slice(p);
                            }
                        };
                        let mut fill = |range: Range<usize>, out: &mut [Vec<f64>]| {
                            for (o, x) in out.iter_mut().zip(&xs) {
                                o.copy_from_slice(&x[range.clone()]);
                            }
                        };
                        decimate_blocks_into(count, n, r, padding, offset, block, &mut fill, &mut sink).unwrap();
                        assert!(parts.windows(2).all(|w| w[1].end == w[0].start), "{parts:?}");
                        assert!(parts.last().is_some_and(|p| p.start == 0) && parts[0].end == whole[0].len(), "{parts:?}");
                        for (a, w) in assembled.iter().zip(&whole) {
                            assert!(a.iter().zip(w).all(|(a, b)| a.to_bits() == b.to_bits()), "sink: r {r} block {block}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn too_short_signals_are_refused() {
        let mut fill = |_: Range<usize>, _: &mut [Vec<f64>]| {};
        let e = decimate_blocks(1, 20, 4, Padding::Matlab, DecimateOffset::Matlab, 8, &mut fill).unwrap_err();
        assert!(e.to_string().contains("more than 24 samples"), "{e}");
    }
}
