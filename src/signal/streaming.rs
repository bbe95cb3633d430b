//! Zero-phase filtering of sample streams, read at every `L`-th sample: the forward pass runs
//! online, one sample at a time, and the backward pass is evaluated only at the kept samples
//! when asked (the IDIM-ILIC identifier's parallel low-pass and down-sampling).
//!
//! Written by hand because no crate offers it: the backward pass of a filter is linear in its
//! state `g` and input `u`, `g <- A g + B u`, output `C g + D u`. Over a block of `L` samples, `g(k) = A^L g(k + L) + sum_i A^(i-1) B u_(k+i)`;
//! the sum is accumulated online as the forward outputs `u` arrive, so a read of `R` kept
//! samples costs `R` small matrix-vector products per series instead of filtering the whole
//! window twice. The end of the stream is handled as `filtfilt` (MATLAB padding) does: odd
//! reflection of the last `3 (nfilt - 1)` inputs, backward state `zi` times the last output.
//! The filter is given as second-order sections: the forward pass runs them in direct form II
//! transposed, the backward pass uses the state space of their cascade (the companion form
//! loses accuracy for poles near z = 1; NOTES.md, "Streaming zero-phase filter").
//! The start differs from `filtfilt` only in that the forward pass is not padded there (it
//! starts at the steady state of the first input); that effect dies out with the filter's
//! memory, long before a window that is read.

use super::Biquad;
use crate::error::{Error, Result};

/// The filter: its second-order sections (the forward pass, direct form II transposed) and
/// the state space of their cascade (the backward pass), with the powers a block read needs.
#[derive(Clone)]
struct Cascade {
    sections: Vec<Biquad>,
    /// Forward steady state per unit input, per section `[z0, z1]`.
    fwd_zi: Vec<[f64; 2]>,
    /// State size `m` (2 per section), `A` (m x m, row-major), `B`, `C`, `D`, and the
    /// backward steady state per unit input.
    m: usize,
    a_mat: Vec<f64>,
    b_vec: Vec<f64>,
    c_vec: Vec<f64>,
    d: f64,
    g_ss: Vec<f64>,
    /// `A^(i-1) B` for i = 1..=L, `[i-1][row]`, and `A^i` for i = 0..=L (m x m each).
    p: Vec<f64>,
    a_pow: Vec<f64>,
}

/// The end of a stream: samples pushed, forward state `z[(2 section + i) * s + series]`, the
/// last `pad + 1` inputs (ring `[slot * s + series]`), and the partial block sum after the last
/// kept sample.
#[derive(Clone)]
struct StreamEnd {
    t: usize,
    z: Vec<f64>,
    tail: Vec<f64>,
    c: Vec<f64>,
}

/// Per kept sample (a ring of `cap` blocks): its forward output `u[series]` and the block sum
/// `c[row * s + series]` of the samples after it.
#[derive(Clone)]
struct Blocks {
    cap: usize,
    u: Vec<f64>,
    c: Vec<f64>,
}

pub struct StreamingFiltfilt {
    reader: StreamReader,
    /// The live end (its partial block sum lives in `blocks`).
    live: StreamEnd,
    blocks: Blocks,
    /// The end frozen by [`snapshot`](StreamingFiltfilt::snapshot).
    snap: StreamEnd,
}

/// What a read needs besides the samples: the filter and the stream's geometry (number of
/// series, block length `L`, first kept sample, end padding length, blocks kept). A clone
/// reads [`FrozenStream`]s on another thread while the stream goes on.
#[derive(Clone)]
pub struct StreamReader {
    s: usize,
    keep: usize,
    offset: usize,
    pad: usize,
    cap: usize,
    cascade: Cascade,
}

/// A stream's end and the kept blocks of the span before it, copied out of the live stream
/// ([`StreamingFiltfilt::freeze`], then [`copy_blocks`](StreamingFiltfilt::copy_blocks) a few
/// at a time while pushing goes on), to be read by a [`StreamReader`] anywhere.
#[derive(Clone)]
pub struct FrozenStream {
    end: StreamEnd,
    blocks: Blocks,
    span: usize,
    /// Kept indices `first ..= last` of the span, the next one to copy, and whether one was
    /// overwritten by the live stream before it was copied.
    first: usize,
    last: usize,
    next: usize,
    lost: bool,
}

impl FrozenStream {
    /// Every block of the span has been copied (or lost).
    pub fn is_complete(&self) -> bool {
        self.lost || self.next > self.last
    }
    /// The samples of the stream when it was frozen.
    pub fn end(&self) -> usize {
        self.end.t
    }
    /// The kept index copied next (the blocks before it, from the span's first, are in).
    pub fn next_block(&self) -> usize {
        self.next
    }
}

/// A view of a stream's end for a read.
struct EndView<'a> {
    n: usize,
    z: &'a [f64],
    tail: &'a [f64],
    last_block: usize,
    c_last: &'a [f64],
}

/// Kept blocks beyond the span, so that a snapshot can still be read a few blocks later.
const SPARE_BLOCKS: usize = 6;

fn matmul(a: &[f64], b: &[f64], m: usize) -> Vec<f64> {
    let mut c = vec![0.0; m * m];
    for r in 0..m {
        for k in 0..m {
            let ark = a[r * m + k];
            if ark != 0.0 {
                for col in 0..m {
                    c[r * m + col] += ark * b[k * m + col];
                }
            }
        }
    }
    c
}

/// `next += A g` for the state of every series (`A` is m x m row-major, states `[row * s + k]`).
fn add_product(a: &[f64], g: &[f64], next: &mut [f64], m: usize, s: usize) {
    for r in 0..m {
        let dst = &mut next[r * s..(r + 1) * s];
        for x in 0..m {
            let arx = a[r * m + x];
            if arx != 0.0 {
                for (d, gv) in dst.iter_mut().zip(&g[x * s..(x + 1) * s]) {
                    *d += arx * gv;
                }
            }
        }
    }
}

impl Cascade {
    /// Sections normalised to `a0 = 1`, the cascade's state space built section by section:
    /// `[[A, 0], [B_s C, A_s]]`, `[B; B_s D]`, `[D_s C, C_s]`, `D_s D`; powers up to `keep`.
    fn new(sections: &[Biquad], keep: usize) -> Result<Cascade> {
        let sec: Vec<Biquad> = sections.iter().map(|q| [q[0] / q[3], q[1] / q[3], q[2] / q[3], 1.0, q[4] / q[3], q[5] / q[3]]).collect();
        let (mut a_mat, mut b_vec, mut c_vec, mut d) = (Vec::<f64>::new(), Vec::<f64>::new(), Vec::<f64>::new(), 1.0);
        let mut fwd_zi = Vec::new();
        for q in &sec {
            let [b0, b1, b2, _, a1, a2] = *q;
            let (as_, bs, cs, ds) = ([-a1, 1.0, -a2, 0.0], [b1 - a1 * b0, b2 - a2 * b0], [1.0, 0.0], b0);
            let m0 = b_vec.len();
            let m1 = m0 + 2;
            let mut a_new = vec![0.0; m1 * m1];
            for r in 0..m0 {
                for c in 0..m0 {
                    a_new[r * m1 + c] = a_mat[r * m0 + c];
                }
            }
            for r in 0..2 {
                for c in 0..m0 {
                    a_new[(m0 + r) * m1 + c] = bs[r] * c_vec[c];
                }
                for c in 0..2 {
                    a_new[(m0 + r) * m1 + m0 + c] = as_[r * 2 + c];
                }
            }
            b_vec.extend(bs.iter().map(|v| v * d));
            c_vec = c_vec.iter().map(|v| ds * v).chain(cs).collect();
            a_mat = a_new;
            d *= ds;
            let gain = (b0 + b1 + b2) / (1.0 + a1 + a2);
            fwd_zi.push([b1 + b2 - gain * (a1 + a2), b2 - gain * a2]);
        }
        let m = b_vec.len();
        let i_minus_a = nalgebra::DMatrix::from_fn(m, m, |r, c| if r == c { 1.0 } else { 0.0 } - a_mat[r * m + c]);
        let g_ss = i_minus_a
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(&b_vec))
            .ok_or_else(|| Error::setting("filter", "a pole at z = 1"))?
            .iter()
            .copied()
            .collect();
        let mut a_pow = vec![0.0; (keep + 1) * m * m];
        for i in 0..m {
            a_pow[i * m + i] = 1.0;
        }
        for k in 1..=keep {
            let next = matmul(&a_mat, &a_pow[(k - 1) * m * m..k * m * m], m);
            a_pow[k * m * m..(k + 1) * m * m].copy_from_slice(&next);
        }
        let mut p = vec![0.0; keep * m];
        for i in 1..=keep {
            let ap = &a_pow[(i - 1) * m * m..i * m * m];
            for r in 0..m {
                p[(i - 1) * m + r] = (0..m).map(|x| ap[r * m + x] * b_vec[x]).sum();
            }
        }
        Ok(Cascade { sections: sec, fwd_zi, m, a_mat, b_vec, c_vec, d, g_ss, p, a_pow })
    }

    /// The forward pass of one sample through the sections (DF2T, SciPy's operation order),
    /// output into `out` (the read's end padding; a push runs [`Pass::series`]).
    #[inline(always)]
    fn forward(&self, s: usize, z: &mut [f64], x: &[f64], out: &mut [f64]) {
        out.copy_from_slice(x);
        for (j, q) in self.sections.iter().enumerate() {
            let [b0, b1, b2, _, a1, a2] = *q;
            let (z0, rest) = z[2 * j * s..(2 * j + 2) * s].split_at_mut(s);
            for ((v, z0), z1) in out.iter_mut().zip(z0.iter_mut()).zip(rest.iter_mut()) {
                let xi = *v;
                let y = *z0 + b0 * xi;
                *z0 = *z1 + xi * b1 - y * a1;
                *z1 = xi * b2 - y * a2;
                *v = y;
            }
        }
    }

    /// The forward state at rest at the level of the first input, section by section
    /// (unit-DC sections pass the level on unchanged; the gain is applied for general ones).
    #[inline(always)]
    fn steady_forward_state(&self, s: usize, x: &[f64], z: &mut [f64]) {
        for (j, zi) in self.fwd_zi.iter().enumerate() {
            let g: f64 = self.sections[..j].iter().map(|q| (q[0] + q[1] + q[2]) / (1.0 + q[4] + q[5])).product();
            for k in 0..s {
                z[2 * j * s + k] = zi[0] * g * x[k];
                z[(2 * j + 1) * s + k] = zi[1] * g * x[k];
            }
        }
    }
}

/// Series fed at once by [`StreamingFiltfilt::push`]: one AVX-512 register, two AVX2 ones.
const CHUNK: usize = 8;

/// One sample's pass over the series (see [`StreamingFiltfilt::push`]).
struct Pass<'a> {
    s: usize,
    sections: &'a [Biquad],
    /// Forward state `z[(2 section + i) s + series]`, input, forward output (at a kept
    /// sample only: its block's `u`), tail slot.
    z: &'a mut [f64],
    x: &'a [f64],
    u: Option<&'a mut [f64]>,
    tail: &'a mut [f64],
    /// `A^(i-1) B` and the block sum it adds to (`c[row s + series]`), if any.
    sum: Option<(&'a [f64], &'a mut [f64])>,
}

impl Pass<'_> {
    /// Series `k0 .. k0 + W`: the sections in direct form II transposed (SciPy's operation
    /// order), the output into `u` and the block sum, the input into the tail.
    #[inline(always)]
    fn series<const W: usize>(&mut self, k0: usize) {
        let s = self.s;
        // Whole arrays in and out: computed in registers, then stored at once (element by
        // element through the struct's slices, the compiler could not vectorise them).
        let mut v: [f64; W] = lanes(self.x, k0);
        for (j, q) in self.sections.iter().enumerate() {
            let [b0, b1, b2, _, a1, a2] = *q;
            let (i0, i1) = (2 * j * s + k0, (2 * j + 1) * s + k0);
            let (z0, z1): ([f64; W], [f64; W]) = (lanes(self.z, i0), lanes(self.z, i1));
            let y: [f64; W] = std::array::from_fn(|l| z0[l] + b0 * v[l]);
            let n0: [f64; W] = std::array::from_fn(|l| z1[l] + v[l] * b1 - y[l] * a1);
            let n1: [f64; W] = std::array::from_fn(|l| v[l] * b2 - y[l] * a2);
            *lanes_mut(self.z, i0) = n0;
            *lanes_mut(self.z, i1) = n1;
            v = y;
        }
        if let Some(u) = self.u.as_mut() {
            *lanes_mut(u, k0) = v;
        }
        *lanes_mut::<W>(self.tail, k0) = lanes(self.x, k0);
        if let Some((p, c)) = self.sum.as_mut() {
            for (row, pr) in p.iter().enumerate() {
                let sum = lanes_mut::<W>(c, row * s + k0);
                *sum = std::array::from_fn(|l| sum[l] + pr * v[l]);
            }
        }
    }
}

/// `x[i..i + W]` as an array.
#[inline(always)]
fn lanes<const W: usize>(x: &[f64], i: usize) -> [f64; W] {
    x[i..i + W].try_into().expect("W entries")
}

/// `x[i..i + W]` as a mutable array.
#[inline(always)]
fn lanes_mut<const W: usize>(x: &mut [f64], i: usize) -> &mut [f64; W] {
    (&mut x[i..i + W]).try_into().expect("W entries")
}

impl StreamingFiltfilt {
    /// `series` streams through `sections` forward and backward, read at samples
    /// `offset + r keep`; reads cover at most `span` samples.
    pub fn new(sections: &[Biquad], series: usize, keep: usize, offset: usize, span: usize) -> Result<StreamingFiltfilt> {
        if sections.is_empty() || keep == 0 || offset >= keep {
            return Err(Error::setting("filter", "at least one section, keep >= 1 and offset < keep"));
        }
        let cascade = Cascade::new(sections, keep)?;
        let m = cascade.m;
        // MATLAB's edge: 3 (nfilt - 1) with nfilt = 2 sections + 1.
        let pad = 3 * (2 * cascade.sections.len());
        let cap = span.div_ceil(keep) + SPARE_BLOCKS;
        let end = || StreamEnd { t: 0, z: vec![0.0; m * series], tail: vec![0.0; (pad + 1) * series], c: vec![0.0; m * series] };
        Ok(StreamingFiltfilt {
            live: StreamEnd { c: Vec::new(), ..end() },
            blocks: Blocks { cap, u: vec![0.0; cap * series], c: vec![0.0; cap * m * series] },
            snap: end(),
            reader: StreamReader { s: series, keep, offset, pad, cap, cascade },
        })
    }

    /// Samples pushed so far.
    pub fn len(&self) -> usize {
        self.live.t
    }
    pub fn is_empty(&self) -> bool {
        self.live.t == 0
    }
    /// Whether sample `t` is a kept one.
    pub fn is_kept(&self, t: usize) -> bool {
        t >= self.reader.offset && (t - self.reader.offset) % self.reader.keep == 0
    }

    /// Feed one sample of every series. Allocates nothing.
    pub fn push(&mut self, x: &[f64]) {
        // Loops over the series: at the widest vector width.
        crate::simd::widest(#[inline(always)] || self.push_any_width(x))
    }

    /// One pass over the series, [`CHUNK`] at a time: the forward sections, the tail ring and
    /// the block sum of each chunk while it is in registers. (Pass by pass, the sections'
    /// loop over the series compiled to scalar code and the push cost 0.44 µs of a 3 µs
    /// IDIM-ILIC step: NOTES.md, issue 15.) Each series gets the same operations as before.
    #[inline(always)]
    fn push_any_width(&mut self, x: &[f64]) {
        let (s, m) = (self.reader.s, self.reader.cascade.m);
        debug_assert_eq!(x.len(), s);
        let t = self.live.t;
        if t == 0 {
            self.reader.cascade.steady_forward_state(s, x, &mut self.live.z);
        }
        // The block sum this sample adds to, and the power of `A` it takes (`c_block +=
        // A^(i-1) B u`); a kept sample closes the previous block and opens its own.
        let (mut target, mut opens) = (None, None);
        if t >= self.reader.offset {
            let (rel, r, cap) = ((t - self.reader.offset) % self.reader.keep, (t - self.reader.offset) / self.reader.keep, self.blocks.cap);
            if rel == 0 {
                target = (r > 0).then(|| ((r - 1) % cap, self.reader.keep));
                opens = Some(r % cap);
            } else {
                target = Some((r % cap, rel));
            }
        }
        let slot = t % (self.reader.pad + 1);
        let mut pass = Pass {
            s,
            sections: &self.reader.cascade.sections,
            z: &mut self.live.z,
            x,
            u: opens.map(|bi| &mut self.blocks.u[bi * s..(bi + 1) * s]),
            tail: &mut self.live.tail[slot * s..(slot + 1) * s],
            sum: target.map(|(block, i)| (&self.reader.cascade.p[(i - 1) * m..i * m], &mut self.blocks.c[block * m * s..(block + 1) * m * s])),
        };
        let whole = s - s % CHUNK;
        for k0 in (0..whole).step_by(CHUNK) {
            pass.series::<CHUNK>(k0);
        }
        for k in whole..s {
            pass.series::<1>(k);
        }
        if let Some(bi) = opens {
            self.blocks.c[bi * m * s..(bi + 1) * m * s].fill(0.0);
        }
        self.live.t += 1;
    }

    /// Freeze the end of the stream as it is now, to be read later with
    /// [`read_snapshot`](Self::read_snapshot) while pushing goes on. Allocates nothing.
    pub fn snapshot(&mut self) {
        let (s, m) = (self.reader.s, self.reader.cascade.m);
        self.snap.t = self.live.t;
        self.snap.z.copy_from_slice(&self.live.z);
        self.snap.tail.copy_from_slice(&self.live.tail);
        if self.live.t > self.reader.offset {
            let bi = self.reader.last_block(self.live.t);
            self.snap.c.copy_from_slice(&self.blocks.c[bi * m * s..(bi + 1) * m * s]);
        }
    }

    /// The reader of this stream (for [`FrozenStream`]s read on another thread).
    pub fn reader(&self) -> StreamReader {
        self.reader.clone()
    }

    /// Room for a frozen span of `span` samples (allocates; [`freeze`](Self::freeze) then
    /// reuses it).
    pub fn frozen(&self, span: usize) -> FrozenStream {
        FrozenStream { end: self.snap.clone(), blocks: self.blocks.clone(), span, first: 1, last: 0, next: 1, lost: false }
    }

    /// Freeze the stream's end as it is now into `f` (its state: about `(2 m + pad + 1)
    /// series` numbers); the span's blocks follow with [`copy_blocks`](Self::copy_blocks).
    /// Allocates nothing.
    pub fn freeze(&self, f: &mut FrozenStream) {
        let (s, m) = (self.reader.s, self.reader.cascade.m);
        let n = self.live.t;
        f.end.t = n;
        f.end.z.copy_from_slice(&self.live.z);
        f.end.tail.copy_from_slice(&self.live.tail);
        if n > self.reader.offset {
            let bi = self.reader.last_block(n);
            f.end.c.copy_from_slice(&self.blocks.c[bi * m * s..(bi + 1) * m * s]);
        }
        (f.first, f.last) = self.reader.kept_range(n, f.span);
        f.next = f.first;
        f.lost = false;
    }

    /// Copy up to `max` more of the frozen span's blocks into `f` (each `(m + 1) series`
    /// numbers); true when every block is in. A block the live stream has overwritten since
    /// the freeze marks the copy lost. Allocates nothing.
    pub fn copy_blocks(&self, f: &mut FrozenStream, max: usize) -> bool {
        let (s, m, cap) = (self.reader.s, self.reader.cascade.m, self.blocks.cap);
        // The newest block opened (its slot reused `cap` blocks later).
        let newest = if self.live.t > self.reader.offset { (self.live.t - 1 - self.reader.offset) / self.reader.keep } else { 0 };
        let stop = f.next.saturating_add(max).min(f.last + 1);
        while !f.lost && f.next < stop {
            let r = f.next;
            if newest >= r + cap {
                f.lost = true;
                break;
            }
            let bi = r % cap;
            f.blocks.u[bi * s..(bi + 1) * s].copy_from_slice(&self.blocks.u[bi * s..(bi + 1) * s]);
            f.blocks.c[bi * m * s..(bi + 1) * m * s].copy_from_slice(&self.blocks.c[bi * m * s..(bi + 1) * m * s]);
            f.next += 1;
        }
        f.is_complete()
    }

    /// [`read`](Self::read) as of the last snapshot; an error once the samples pushed since
    /// have overwritten blocks of its span (more than a few blocks later).
    pub fn read_snapshot(&self, span: usize, times: &mut Vec<usize>, out: &mut Vec<f64>) -> Result<()> {
        let n = self.snap.t;
        let span_blocks = span.div_ceil(self.reader.keep) + 1;
        let since = (self.live.t - n).div_ceil(self.reader.keep);
        if span_blocks + since >= self.blocks.cap {
            return Err(Error::numerical(format!("the window was read {} samples after it ended: too late", self.live.t - n)));
        }
        let end = EndView { n, z: &self.snap.z, tail: &self.snap.tail, last_block: self.reader.last_block(n), c_last: &self.snap.c };
        self.reader.read_from(&self.blocks, &end, span, times, out)
    }

    /// The zero-phase filtered values at the kept samples of the last `span` samples, as if
    /// the stream ended now: sample indices in increasing time into `times`, and
    /// `values[row * series + k]` into `out` (both cleared first).
    pub fn read(&self, span: usize, times: &mut Vec<usize>, out: &mut Vec<f64>) -> Result<()> {
        let n = self.live.t;
        let bi = self.reader.last_block(n);
        let (s, m) = (self.reader.s, self.reader.cascade.m);
        let end = EndView { n, z: &self.live.z, tail: &self.live.tail, last_block: bi, c_last: &self.blocks.c[bi * m * s..(bi + 1) * m * s] };
        self.reader.read_from(&self.blocks, &end, span, times, out)
    }
}

impl StreamReader {
    /// The kept indices `first ..= last` of the `span` samples before stream end `n`.
    fn kept_range(&self, n: usize, span: usize) -> (usize, usize) {
        let first = n.saturating_sub(span);
        let last = if n > self.offset { (n - 1 - self.offset) / self.keep } else { 0 };
        let k_first = if first <= self.offset { 0 } else { (first - self.offset).div_ceil(self.keep) };
        (k_first, last)
    }

    /// [`read`](StreamingFiltfilt::read) of the span frozen in `frozen`, as of its end: an error
    /// when a block was overwritten before it was copied, or the copy is not complete.
    pub fn read_frozen(&self, frozen: &FrozenStream, times: &mut Vec<usize>, out: &mut Vec<f64>) -> Result<()> {
        if frozen.lost {
            return Err(Error::numerical("the window's samples were overwritten before they were copied for the solve (the copy fell behind the stream)"));
        }
        if !frozen.is_complete() {
            return Err(Error::numerical("the window's copy is not complete"));
        }
        let n = frozen.end.t;
        let end = EndView { n, z: &frozen.end.z, tail: &frozen.end.tail, last_block: self.last_block(n), c_last: &frozen.end.c };
        self.read_from(&frozen.blocks, &end, frozen.span, times, out)
    }

    /// The block holding the partial sum at stream end `n`.
    fn last_block(&self, n: usize) -> usize {
        if n > self.offset { ((n - 1 - self.offset) / self.keep) % self.cap } else { 0 }
    }

    /// The backward state at the stream's last sample: the end padding (odd reflection of the
    /// last inputs) filtered forward from the end's state, then backward from the steady state
    /// of its last output, `g = G(n - 1)`.
    fn backward_state_at_end(&self, end: &EndView) -> Vec<f64> {
        let (s, m, pad) = (self.s, self.cascade.m, self.pad);
        let slot = |t: usize| (t % (pad + 1)) * s;
        let last = slot(end.n - 1);
        let mut z = end.z.to_vec();
        let mut u_ext = vec![0.0; pad * s];
        let mut x_ext = vec![0.0; s];
        for i in 1..=pad {
            let past = slot(end.n - 1 - i);
            for k in 0..s {
                x_ext[k] = 2.0 * end.tail[last + k] - end.tail[past + k];
            }
            self.cascade.forward(s, &mut z, &x_ext, &mut u_ext[(i - 1) * s..i * s]);
        }
        let mut g = vec![0.0; m * s];
        for r in 0..m {
            for k in 0..s {
                g[r * s + k] = self.cascade.g_ss[r] * u_ext[(pad - 1) * s + k];
            }
        }
        let mut next = vec![0.0; m * s];
        for i in (1..=pad).rev() {
            let u = &u_ext[(i - 1) * s..i * s];
            for r in 0..m {
                for (d, uv) in next[r * s..(r + 1) * s].iter_mut().zip(u) {
                    *d = self.cascade.b_vec[r] * uv;
                }
            }
            add_product(&self.cascade.a_mat, &g, &mut next, m, s);
            std::mem::swap(&mut g, &mut next);
        }
        g
    }

    /// The read at a stream end: the backward state carried from block to block, from the last
    /// kept sample back to the first one inside the span.
    fn read_from(&self, blocks: &Blocks, end: &EndView, span: usize, times: &mut Vec<usize>, out: &mut Vec<f64>) -> Result<()> {
        let (s, m, n) = (self.s, self.cascade.m, end.n);
        times.clear();
        out.clear();
        if n <= self.pad || n <= self.offset {
            return Err(Error::numerical("too few samples to filter"));
        }
        if span.div_ceil(self.keep) + 1 >= blocks.cap {
            return Err(Error::numerical("the span read is longer than the filter keeps"));
        }
        let mut g = self.backward_state_at_end(end);
        let mut next = vec![0.0; m * s];
        let (k_first, r_last) = self.kept_range(n, span);
        if k_first > r_last {
            return Ok(());
        }
        out.resize((r_last - k_first + 1) * s, 0.0);
        let mut steps = n - 1 - (self.offset + r_last * self.keep);
        for r in (k_first..=r_last).rev() {
            let bi = r % blocks.cap;
            let ap = &self.cascade.a_pow[steps * m * m..(steps + 1) * m * m];
            if r == r_last {
                debug_assert_eq!(bi, end.last_block);
                next.copy_from_slice(end.c_last);
            } else {
                next.copy_from_slice(&blocks.c[bi * m * s..(bi + 1) * m * s]);
            }
            add_product(ap, &g, &mut next, m, s);
            std::mem::swap(&mut g, &mut next);
            self.output(&g, &blocks.u[bi * s..(bi + 1) * s], &mut out[(r - k_first) * s..(r - k_first + 1) * s]);
            steps = self.keep;
        }
        times.extend((k_first..=r_last).map(|r| self.offset + r * self.keep));
        Ok(())
    }

    /// The backward pass's output `C g + D u` at a kept sample.
    fn output(&self, g: &[f64], u: &[f64], o: &mut [f64]) {
        let s = self.s;
        for (ov, uv) in o.iter_mut().zip(u) {
            *ov = self.cascade.d * uv;
        }
        for (x, &cx) in self.cascade.c_vec.iter().enumerate() {
            if cx != 0.0 {
                for (ov, gv) in o.iter_mut().zip(&g[x * s..(x + 1) * s]) {
                    *ov += cx * gv;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::{butter, butter_sos, filtfilt, Padding};

    /// Against filtfilt of the whole stream (MATLAB padding): equal up to round-off away from
    /// the stream's start, at every kept sample of the span, for ends on and between kept
    /// samples.
    #[test]
    fn matches_filtfilt_at_the_kept_samples() {
        let tf = butter(4, 2.0 * 5.0 * 1e-3).unwrap();
        let x: Vec<Vec<f64>> = (0..3)
            .map(|k| (0..6000).map(|i| { let t = i as f64 * 1e-3; (1.3 * t + k as f64).sin() + 0.3 * (17.0 * t).cos() + 0.1 * k as f64 * t }).collect())
            .collect();
        for (keep, offset, n) in [(50, 25, 6000), (50, 25, 5987), (7, 0, 4001), (1, 0, 4500)] {
            let mut f = StreamingFiltfilt::new(&butter_sos(4, 2.0 * 5.0 * 1e-3).unwrap(), 3, keep, offset, 2000).unwrap();
            for i in 0..n {
                f.push(&[x[0][i], x[1][i], x[2][i]]);
            }
            let (mut times, mut out) = (Vec::new(), Vec::new());
            f.read(2000, &mut times, &mut out).unwrap();
            // A frozen copy, one block a sample while the stream goes on, reads the same
            // values on another reader; copied too slowly, it is lost, and says so.
            let (mut frozen, mut slow) = (f.frozen(2000), f.frozen(2000));
            f.freeze(&mut frozen);
            f.freeze(&mut slow);
            let reader = f.reader();
            let mut i = 0;
            while !f.copy_blocks(&mut frozen, 1) {
                f.copy_blocks(&mut slow, usize::from(i % (4 * keep) == 0));
                f.push(&[x[0][i], x[1][i], x[2][i]]);
                i += 1;
            }
            let (mut t3, mut o3) = (Vec::new(), Vec::new());
            reader.read_frozen(&frozen, &mut t3, &mut o3).unwrap();
            assert_eq!((&t3, &o3), (&times, &out));
            while !f.copy_blocks(&mut slow, usize::from(i % (4 * keep) == 0)) {
                f.push(&[x[0][i % n], x[1][i % n], x[2][i % n]]);
                i += 1;
            }
            let lost = reader.read_frozen(&slow, &mut t3, &mut o3).unwrap_err().to_string();
            assert!(lost.contains("overwritten"), "{lost}");
            let mut f = StreamingFiltfilt::new(&butter_sos(4, 2.0 * 5.0 * 1e-3).unwrap(), 3, keep, offset, 2000).unwrap();
            for i in 0..n {
                f.push(&[x[0][i], x[1][i], x[2][i]]);
            }
            // A snapshot read a few blocks later gives the same values; much later, an error.
            f.snapshot();
            for i in 0..2 * keep {
                f.push(&[x[0][i], x[1][i], x[2][i]]);
            }
            let (mut t2, mut o2) = (Vec::new(), Vec::new());
            f.read_snapshot(2000, &mut t2, &mut o2).unwrap();
            assert_eq!((&t2, &o2), (&times, &out));
            for i in 0..8 * keep {
                f.push(&[x[0][i], x[1][i], x[2][i]]);
            }
            assert!(f.read_snapshot(2000, &mut t2, &mut o2).is_err());
            assert!(times.iter().all(|t| *t >= n - 2000 && f.is_kept(*t)) && times.windows(2).all(|w| w[1] - w[0] == keep));
            assert_eq!(times.len(), (n - 1 - offset) / keep - (n - 2000 + keep - 1 - offset) / keep + 1);
            for k in 0..3 {
                let reference = filtfilt(&tf, &x[k][..n], Padding::Matlab).unwrap();
                for (r, t) in times.iter().enumerate() {
                    let d = (out[r * 3 + k] - reference[*t]).abs();
                    // The b/a filtfilt itself carries about 4e-10 of round-off at this cut-off
                    // (SciPy's sosfiltfilt and filtfilt differ by that much).
                    assert!(d < 2e-9, "keep {keep}, n {n}, series {k}, sample {t}: {d:e}");
                }
            }
        }
    }
}
