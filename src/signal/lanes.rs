//! Zero-phase filtering of many signals side by side (the columns of `W` in parallel
//! decimation): each signal one lane of an interleaved buffer, so that the recursions, which
//! cannot be vectorised along time, are vectorised across signals.
//!
//! The lane count follows the machine's vector width, chosen at run time: 8 lanes in one
//! AVX-512 register, 4 in one AVX2 register, 4 in portable code otherwise. Every lane runs
//! the scalar recursion's operations in the scalar order, without fused multiply-adds, so
//! the result is bit-identical whatever the width (a test checks it against the one-lane
//! loop and the scalar `lfilter`). Hand-written: the recursions are a few lines, and what
//! matters is their operation order (SciPy's) and the lane layout, which no filtering crate
//! exposes; the registers are explicit because the auto-vectoriser laid the state out along
//! its entries, with gathers and scatters (4-5 ns per sample and lane against 0.3 here).

use super::Biquad;

/// The samples of each filtered signal that are returned: `start, start + step, ...`
/// (`step = r` for decimation, so the full-rate result is never stored).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Keep {
    pub start: usize,
    pub step: usize,
}

impl Keep {
    /// Every sample.
    pub const ALL: Keep = Keep { start: 0, step: 1 };

    /// How many of `n` samples it names.
    pub fn count(self, n: usize) -> usize {
        if self.start < n { (n - self.start).div_ceil(self.step) } else { 0 }
    }
}

/// A filter ready for the lanes: coefficients normalised by `a0`, and the steady state per
/// unit input (the edge initial conditions of `filtfilt`).
pub(super) enum Prepared {
    /// Direct form II transposed of a transfer function: `b`, `a` (length `m + 1`), `zi` (`m`).
    Tf { b: Vec<f64>, a: Vec<f64>, zi: Vec<f64> },
    /// A cascade of sections `[b0, b1, b2, 1, a1, a2]`, each with its steady state for a unit
    /// level at its input, `zi[k] * level[k]`.
    Sos { sections: Vec<Biquad>, zi: Vec<[f64; 2]>, level: Vec<f64> },
}

/// Which samples of each signal are taken as zero before the filter (a dead band applied at
/// the filter's input without a masked copy of each signal): none, or one optional mask per
/// signal, as long as it.
pub type Zero<'a> = &'a [Option<&'a [bool]>];

/// The masks of `xs[range]` (none when `zero` is empty).
fn zero_part<'a>(zero: Zero<'a>, range: std::ops::Range<usize>) -> Zero<'a> {
    if zero.is_empty() { zero } else { &zero[range] }
}

/// Filter every signal (each of length `n`, extended by `pad` at both ends) forward then
/// backward, and return the kept samples, at the widest lane count the machine runs, the
/// signals shared among `threads` threads (0: one per core) in whole groups of lanes. The
/// samples `zero` marks are filtered as zeros.
pub(super) fn filtfilt_lanes(f: &Prepared, xs: &[&[f64]], zero: Zero, pad: usize, keep: Keep, threads: usize) -> Vec<Vec<f64>> {
    const GROUP: usize = 8;
    let groups = xs.len().div_ceil(GROUP);
    let threads = crate::parallel::thread_count(threads, groups);
    if threads <= 1 {
        return filtfilt_widest(f, xs, zero, pad, keep);
    }
    let per = groups.div_ceil(threads) * GROUP;
    std::thread::scope(|scope| {
        let handles: Vec<_> = xs.chunks(per).enumerate().map(|(i, part)| scope.spawn(move || filtfilt_widest(f, part, zero_part(zero, i * per..i * per + part.len()), pad, keep))).collect();
        handles.into_iter().flat_map(|h| h.join().expect("a filtering thread panicked")).collect()
    })
}

/// [`filtfilt_lanes`] on the calling thread.
fn filtfilt_widest(f: &Prepared, xs: &[&[f64]], zero: Zero, pad: usize, keep: Keep) -> Vec<Vec<f64>> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has just been found to support AVX-512F.
            return unsafe { run_avx512(f, xs, zero, pad, keep) };
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has just been found to support AVX2.
            return unsafe { run_avx2(f, xs, zero, pad, keep) };
        }
    }
    run::<4, Portable<4>>(f, xs, zero, pad, keep)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn run_avx512(f: &Prepared, xs: &[&[f64]], zero: Zero, pad: usize, keep: Keep) -> Vec<Vec<f64>> {
    run::<8, x86::Avx512>(f, xs, zero, pad, keep)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_avx2(f: &Prepared, xs: &[&[f64]], zero: Zero, pad: usize, keep: Keep) -> Vec<Vec<f64>> {
    run::<4, x86::Avx2>(f, xs, zero, pad, keep)
}

/// `L` lanes in a register: the four operations the recursions use. Implementations must
/// round each lane exactly as the scalar operation does (no fused multiply-add).
pub(super) trait Lanes<const L: usize>: Copy {
    fn load(v: &[f64; L]) -> Self;
    fn store(self, v: &mut [f64; L]);
    fn splat(x: f64) -> Self;
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    /// Each lane whose `zero` entry is true set to `+0.0`, the others unchanged (a select).
    fn zero_where(self, zero: &[bool; L]) -> Self;
    /// The `L x L` transpose: lane `l` of result `i` is lane `i` of `rows[l]`.
    fn transpose(rows: [Self; L]) -> [Self; L];
}

/// Lanes as a plain array (any width; the compiler vectorises what it can).
#[derive(Clone, Copy)]
pub(super) struct Portable<const L: usize>([f64; L]);

impl<const L: usize> Lanes<L> for Portable<L> {
    #[inline(always)]
    fn load(v: &[f64; L]) -> Self {
        Portable(*v)
    }
    #[inline(always)]
    fn store(self, v: &mut [f64; L]) {
        *v = self.0;
    }
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Portable([x; L])
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Portable(std::array::from_fn(|l| self.0[l] + o.0[l]))
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Portable(std::array::from_fn(|l| self.0[l] - o.0[l]))
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Portable(std::array::from_fn(|l| self.0[l] * o.0[l]))
    }
    #[inline(always)]
    fn zero_where(self, zero: &[bool; L]) -> Self {
        Portable(std::array::from_fn(|l| if zero[l] { 0.0 } else { self.0[l] }))
    }
    #[inline(always)]
    fn transpose(rows: [Self; L]) -> [Self; L] {
        std::array::from_fn(|i| Portable(std::array::from_fn(|l| rows[l].0[i])))
    }
}

/// The x86-64 registers. Their methods are only reached from functions compiled with the
/// matching target feature, after the CPU was found to have it.
#[cfg(target_arch = "x86_64")]
pub(super) mod x86 {
    use super::Lanes;
    use std::arch::x86_64::*;

    #[derive(Clone, Copy)]
    pub struct Avx512(__m512d);
    #[derive(Clone, Copy)]
    pub struct Avx2(__m256d);

    // SAFETY (every block below): the intrinsics need AVX-512F (AVX) and are inlined only
    // into `run_avx512` (`run_avx2`), which the dispatcher calls after detecting the feature;
    // loads and stores are unaligned ones through references to 8 (4) f64.
    impl Lanes<8> for Avx512 {
        #[inline(always)]
        fn load(v: &[f64; 8]) -> Self {
            unsafe { Avx512(_mm512_loadu_pd(v.as_ptr())) }
        }
        #[inline(always)]
        fn store(self, v: &mut [f64; 8]) {
            unsafe { _mm512_storeu_pd(v.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn splat(x: f64) -> Self {
            unsafe { Avx512(_mm512_set1_pd(x)) }
        }
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            unsafe { Avx512(_mm512_add_pd(self.0, o.0)) }
        }
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            unsafe { Avx512(_mm512_sub_pd(self.0, o.0)) }
        }
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            unsafe { Avx512(_mm512_mul_pd(self.0, o.0)) }
        }
        #[inline(always)]
        fn zero_where(self, zero: &[bool; 8]) -> Self {
            // The eight bools (bytes 0 or 1) as one word, their low bits gathered into a mask.
            let bytes = u64::from_le_bytes(zero.map(u8::from));
            let set = (bytes.wrapping_mul(0x0102_0408_1020_4080) >> 56) as u8;
            unsafe { Avx512(_mm512_maskz_mov_pd(!set, self.0)) }
        }
        #[inline(always)]
        fn transpose(rows: [Self; 8]) -> [Self; 8] {
            unsafe { crate::simd::transpose::x86::transpose8(rows.map(|r| r.0)).map(Avx512) }
        }
    }

    impl Lanes<4> for Avx2 {
        #[inline(always)]
        fn load(v: &[f64; 4]) -> Self {
            unsafe { Avx2(_mm256_loadu_pd(v.as_ptr())) }
        }
        #[inline(always)]
        fn store(self, v: &mut [f64; 4]) {
            unsafe { _mm256_storeu_pd(v.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn splat(x: f64) -> Self {
            unsafe { Avx2(_mm256_set1_pd(x)) }
        }
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            unsafe { Avx2(_mm256_add_pd(self.0, o.0)) }
        }
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            unsafe { Avx2(_mm256_sub_pd(self.0, o.0)) }
        }
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            unsafe { Avx2(_mm256_mul_pd(self.0, o.0)) }
        }
        #[inline(always)]
        fn zero_where(self, zero: &[bool; 4]) -> Self {
            // All-ones where a lane is kept, as the blend's mask.
            let keep = zero.map(|z| if z { 0.0 } else { f64::from_bits(u64::MAX) });
            unsafe { Avx2(_mm256_and_pd(self.0, _mm256_loadu_pd(keep.as_ptr()))) }
        }
        #[inline(always)]
        fn transpose(rows: [Self; 4]) -> [Self; 4] {
            unsafe { crate::simd::transpose::x86::transpose4(rows.map(|r| r.0)).map(Avx2) }
        }
    }
}

/// Samples per block of the forward pass: the block is extended into the lanes and filtered
/// while it is in the first-level cache, so the buffer goes to memory once.
const BLOCK: usize = 256;

/// [`filtfilt_lanes`] at `L` lanes in registers `V`, compiled for whatever features its
/// caller enables.
#[inline(always)]
pub(super) fn run<const L: usize, V: Lanes<L>>(f: &Prepared, xs: &[&[f64]], zero: Zero, pad: usize, keep: Keep) -> Vec<Vec<f64>> {
    let n = xs.first().map_or(0, |x| x.len());
    let len = n + 2 * pad;
    let kept = keep.count(n);
    let mut out = Vec::with_capacity(xs.len());
    let mut ext = vec![[0.0f64; L]; len];
    for (c, chunk) in xs.chunks(L).enumerate() {
        let zeros = zero_part(zero, c * L..c * L + chunk.len());
        let mut state = None;
        for b0 in (0..len).step_by(BLOCK) {
            let block = b0..(b0 + BLOCK).min(len);
            extend_lanes_tiled::<L, V>(&mut ext, chunk, zeros, pad, block.clone());
            let st = state.get_or_insert_with(|| State::initial(f, ext[0]));
            st.advance::<V>(f, &mut ext[block], false);
        }
        State::initial(f, ext[len - 1]).advance::<V>(f, &mut ext, true);
        out.extend((0..chunk.len()).map(|lane| (0..kept).map(|i| ext[pad + keep.start + i * keep.step][lane]).collect::<Vec<f64>>()));
    }
    out
}

/// The response of the filter to a unit impulse from rest, `len` samples (one lane, forward).
pub(super) fn impulse_response(f: &Prepared, len: usize) -> Vec<f64> {
    let mut ext = vec![[0.0f64; 1]; len];
    if let Some(first) = ext.first_mut() {
        first[0] = 1.0;
    }
    State::initial(f, [0.0]).advance::<Portable<1>>(f, &mut ext, false);
    ext.into_iter().map(|[v]| v).collect()
}

/// The state of a pass, of a size known at compile time for the common filters (so that it
/// stays in registers and the loops unroll), or on the heap.
#[derive(Clone)]
pub(super) enum State<const L: usize> {
    Tf4([[f64; L]; 4]),
    Tf6([[f64; L]; 6]),
    Tf8([[f64; L]; 8]),
    Tf(Vec<[f64; L]>),
    Sos4([[[f64; L]; 2]; 4]),
    Sos(Vec<[[f64; L]; 2]>),
}

impl<const L: usize> State<L> {
    /// The steady state for a constant input `x0` in every lane (`filtfilt`'s edge).
    #[inline(always)]
    pub(super) fn initial(f: &Prepared, x0: [f64; L]) -> State<L> {
        match f {
            Prepared::Tf { zi, .. } => {
                let init = |i: usize| -> [f64; L] { std::array::from_fn(|l| zi[i] * x0[l]) };
                match zi.len() {
                    4 => State::Tf4(std::array::from_fn(init)),
                    6 => State::Tf6(std::array::from_fn(init)),
                    8 => State::Tf8(std::array::from_fn(init)),
                    m => State::Tf((0..m).map(init).collect()),
                }
            }
            Prepared::Sos { zi, level, .. } => {
                let init = |k: usize| -> [[f64; L]; 2] { [std::array::from_fn(|l| zi[k][0] * level[k] * x0[l]), std::array::from_fn(|l| zi[k][1] * level[k] * x0[l])] };
                if zi.len() == 4 {
                    State::Sos4(std::array::from_fn(init))
                } else {
                    State::Sos((0..zi.len()).map(init).collect())
                }
            }
        }
    }

    /// Filter `ext` in place (backward when `reverse`), carrying the state on.
    #[inline(always)]
    pub(super) fn advance<V: Lanes<L>>(&mut self, f: &Prepared, ext: &mut [[f64; L]], reverse: bool) {
        match (f, self) {
            (Prepared::Tf { b, a, .. }, State::Tf4(z)) => df2t_fixed::<4, L, V>(ext, b, a, z, reverse),
            (Prepared::Tf { b, a, .. }, State::Tf6(z)) => df2t_fixed::<6, L, V>(ext, b, a, z, reverse),
            (Prepared::Tf { b, a, .. }, State::Tf8(z)) => df2t_fixed::<8, L, V>(ext, b, a, z, reverse),
            (Prepared::Tf { b, a, .. }, State::Tf(z)) => df2t::<L, V>(ext, b, a, z, reverse),
            (Prepared::Sos { sections, .. }, State::Sos4(z)) => cascade_fixed::<4, L, V>(ext, sections, z, reverse),
            (Prepared::Sos { sections, .. }, State::Sos(z)) => {
                for (q, zk) in sections.iter().zip(z.iter_mut()) {
                    cascade_fixed::<1, L, V>(ext, std::slice::from_ref(q), std::array::from_mut(zk), reverse);
                }
            }
            _ => unreachable!("a state is made for its filter"),
        }
    }
}

/// Samples `range` of the interleaved lanes of `ext` (`n + 2 pad` long) from up to `L`
/// signals of `n` samples, each extended at both ends by its odd reflection about the end
/// sample (MATLAB's and SciPy's `filtfilt` padding). Unused lanes keep whatever they held:
/// they are never read.
#[inline(always)]
fn extend_lanes<const L: usize>(ext: &mut [[f64; L]], chunk: &[&[f64]], pad: usize, range: std::ops::Range<usize>) {
    extend_lanes_with(ext, chunk.len(), chunk[0].len(), pad, range, |lane, i| chunk[lane][i]);
}

/// [`extend_lanes`] of the signals with the samples `zero` marks taken as zeros (the padding
/// reflects the zeroed values, as it would a zeroed copy's).
fn extend_lanes_zeroed<const L: usize>(ext: &mut [[f64; L]], chunk: &[&[f64]], zero: Zero, pad: usize, range: std::ops::Range<usize>) {
    extend_lanes_with(ext, chunk.len(), chunk[0].len(), pad, range, |lane, i| if zero[lane].is_some_and(|z| z[i]) { 0.0 } else { chunk[lane][i] });
}

/// [`extend_lanes`] (and [`extend_lanes_zeroed`] where `zero` marks samples) with the
/// samples inside the signals moved in tiles when the chunk fills every lane: each signal's
/// next `L` samples loaded as one register, the marked ones cleared, the `L x L` tile
/// transposed into `L` samples of lanes. The same values bit for bit (loads, selects and
/// shuffles); the padding, a partial chunk and a tail shorter than a tile go sample by
/// sample. Each series is fetched a block ahead ([`PREFETCH`]): the filling had been half of
/// a decimation's time, waiting on the series' reads from memory (the tiles alone measured
/// the same as the sample-by-sample copy; they give the prefetch one line per series a tile).
#[inline(always)]
fn extend_lanes_tiled<const L: usize, V: Lanes<L>>(ext: &mut [[f64; L]], chunk: &[&[f64]], zero: Zero, pad: usize, range: std::ops::Range<usize>) {
    let masked = zero.iter().any(Option::is_some);
    let by_sample = |ext: &mut [[f64; L]], r: std::ops::Range<usize>| {
        if masked {
            extend_lanes_zeroed(ext, chunk, zero, pad, r);
        } else {
            extend_lanes(ext, chunk, pad, r);
        }
    };
    let n = chunk[0].len();
    let inner = range.start.max(pad)..range.end.min(pad + n);
    if chunk.len() < L || inner.len() < L {
        by_sample(ext, range);
        return;
    }
    let tiles_end = inner.start + inner.len() / L * L;
    by_sample(ext, range.start..inner.start);
    for k in (inner.start..tiles_end).step_by(L) {
        let i = k - pad;
        for x in chunk {
            prefetch(x, i + PREFETCH);
        }
        let rows: [V; L] = std::array::from_fn(|l| {
            let x = V::load(chunk[l][i..i + L].try_into().expect("a tile of L samples"));
            match zero.get(l).copied().flatten() {
                Some(z) => x.zero_where(z[i..i + L].try_into().expect("a tile of L samples")),
                None => x,
            }
        });
        for (s, v) in V::transpose(rows).into_iter().enumerate() {
            v.store(&mut ext[k + s]);
        }
    }
    by_sample(ext, tiles_end..range.end);
}

/// How far ahead of the tile the signals are fetched into the cache [samples]: a block (the
/// filter works on the block in between). The series of a decimation are read from memory
/// (a selection holds hundreds of megabytes of them); without the hint a decimation of 181
/// series of 45 000 samples took 12-15 ms, with it 7-9 ms (2 threads on the 2-core VM).
const PREFETCH: usize = BLOCK;

/// A hint to fetch `x[at]`'s cache line (nothing past the end, nothing off x86-64).
#[inline(always)]
fn prefetch(x: &[f64], at: usize) {
    #[cfg(target_arch = "x86_64")]
    if let Some(v) = x.get(at) {
        // SAFETY: a prefetch of an address inside the slice; SSE is part of x86-64.
        unsafe { std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>((v as *const f64).cast()) };
    }
}

/// [`extend_lanes`] of `lanes` signals of `n` samples read through `at(lane, sample)`.
#[inline(always)]
fn extend_lanes_with<const L: usize>(ext: &mut [[f64; L]], lanes: usize, n: usize, pad: usize, range: std::ops::Range<usize>, at: impl Fn(usize, usize) -> f64) {
    // Sample by sample, the lanes innermost: each sample's lanes are one contiguous store
    // (a signal-by-signal loop was vectorised as scatters into the interleaved buffer).
    for k in range.start..range.end.min(pad) {
        for lane in 0..lanes {
            ext[k][lane] = 2.0 * at(lane, 0) - at(lane, pad - k);
        }
    }
    for k in range.start.max(pad)..range.end.min(pad + n) {
        for lane in 0..lanes {
            ext[k][lane] = at(lane, k - pad);
        }
    }
    for k in range.start.max(pad + n)..range.end {
        let i = k - pad - n;
        for lane in 0..lanes {
            ext[k][lane] = 2.0 * at(lane, n - 1) - at(lane, n - 2 - i);
        }
    }
}

/// Every sample of `ext`, forward or backward, through `step`.
#[inline(always)]
fn sweep<const L: usize>(ext: &mut [[f64; L]], reverse: bool, mut step: impl FnMut(&mut [f64; L])) {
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

/// One DF2T pass over the lanes for a state of `M` entries known at compile time, in
/// registers: `y = z0 + b0 x`, `z_i = z_(i+1) + x b_(i+1) - y a_(i+1)` (SciPy's `lfilter`
/// order).
#[inline(always)]
fn df2t_fixed<const M: usize, const L: usize, V: Lanes<L>>(ext: &mut [[f64; L]], b: &[f64], a: &[f64], z: &mut [[f64; L]; M], reverse: bool) {
    let b0 = V::splat(b[0]);
    let bs: [V; M] = std::array::from_fn(|i| V::splat(b[i + 1]));
    let as_: [V; M] = std::array::from_fn(|i| V::splat(a[i + 1]));
    let mut zl: [V; M] = std::array::from_fn(|i| V::load(&z[i]));
    sweep(ext, reverse, #[inline(always)] |v| {
        let x = V::load(v);
        let y = zl[0].add(b0.mul(x));
        for i in 0..M - 1 {
            zl[i] = zl[i + 1].add(x.mul(bs[i])).sub(y.mul(as_[i]));
        }
        zl[M - 1] = x.mul(bs[M - 1]).sub(y.mul(as_[M - 1]));
        y.store(v);
    });
    for i in 0..M {
        zl[i].store(&mut z[i]);
    }
}

/// [`df2t_fixed`] for a state of any length (`m = 0`: a pure gain), held in memory.
#[inline(always)]
fn df2t<const L: usize, V: Lanes<L>>(ext: &mut [[f64; L]], b: &[f64], a: &[f64], z: &mut [[f64; L]], reverse: bool) {
    let m = z.len();
    sweep(ext, reverse, #[inline(always)] |v| {
        let x = V::load(v);
        if m == 0 {
            x.mul(V::splat(b[0])).store(v);
            return;
        }
        let y = V::load(&z[0]).add(V::splat(b[0]).mul(x));
        for i in 0..m - 1 {
            V::load(&z[i + 1]).add(x.mul(V::splat(b[i + 1]))).sub(y.mul(V::splat(a[i + 1]))).store(&mut z[i]);
        }
        x.mul(V::splat(b[m])).sub(y.mul(V::splat(a[m]))).store(&mut z[m - 1]);
        y.store(v);
    });
}

/// `S` second-order sections in cascade (direct form II transposed), all of them at each
/// sample before the next: one sweep over the buffer instead of `S`, and `S` independent
/// recursions in flight (each section's result is the same as in a pass of its own: it
/// depends only on its input sequence).
#[inline(always)]
fn cascade_fixed<const S: usize, const L: usize, V: Lanes<L>>(ext: &mut [[f64; L]], sections: &[Biquad], z: &mut [[[f64; L]; 2]; S], reverse: bool) {
    let q: [[V; 6]; S] = std::array::from_fn(|k| std::array::from_fn(|i| V::splat(sections[k][i])));
    let mut zl: [[V; 2]; S] = std::array::from_fn(|k| [V::load(&z[k][0]), V::load(&z[k][1])]);
    sweep(ext, reverse, #[inline(always)] |v| {
        let mut x = V::load(v);
        for k in 0..S {
            let [b0, b1, b2, _, a1, a2] = q[k];
            let y = zl[k][0].add(b0.mul(x));
            zl[k][0] = zl[k][1].add(x.mul(b1)).sub(y.mul(a1));
            zl[k][1] = x.mul(b2).sub(y.mul(a2));
            x = y;
        }
        x.store(v);
    });
    for k in 0..S {
        zl[k][0].store(&mut z[k][0]);
        zl[k][1].store(&mut z[k][1]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::{cheby1, cheby1_sos, filtfilt_many, lfilter, lfilter_zi, sosfiltfilt_many, Padding};

    fn signals(count: usize, n: usize) -> Vec<Vec<f64>> {
        (0..count).map(|s| (0..n).map(|k| ((k * (s + 3)) as f64 * 0.0137).sin() + 0.1 * s as f64 + ((k * 7919 + s * 104729) % 1009) as f64 * 1e-4).collect()).collect()
    }

    /// MATLAB's `filtfilt` of one signal with the scalar `lfilter`, the definition the lanes
    /// must reproduce bit for bit.
    fn scalar_filtfilt(tf: &crate::signal::TransferFunction, x: &[f64]) -> Vec<f64> {
        let pad = Padding::Matlab.len(tf);
        let n = x.len();
        let mut e: Vec<f64> = (0..pad).map(|i| 2.0 * x[0] - x[pad - i]).chain(x.iter().copied()).chain((0..pad).map(|i| 2.0 * x[n - 1] - x[n - 2 - i])).collect();
        let zi = lfilter_zi(tf).unwrap();
        let mut z: Vec<f64> = zi.iter().map(|v| v * e[0]).collect();
        lfilter(tf, &mut e, &mut z);
        e.reverse();
        let mut z: Vec<f64> = zi.iter().map(|v| v * e[0]).collect();
        lfilter(tf, &mut e, &mut z);
        e.reverse();
        e[pad..pad + n].to_vec()
    }

    #[test]
    fn every_lane_width_is_bit_identical_to_the_scalar_recursion() {
        let xs = signals(11, 700);
        let refs: Vec<&[f64]> = xs.iter().map(|x| x.as_slice()).collect();
        let tf = cheby1(8, 0.05, 0.08).unwrap();
        let dispatched = filtfilt_many(&tf, &refs, Padding::Matlab).unwrap();
        for (x, d) in xs.iter().zip(&dispatched) {
            assert_eq!(&scalar_filtfilt(&tf, x), d);
        }
        // The portable code at every width, whatever the dispatch chose.
        let prepared = crate::signal::filtfilt::prepare_tf(&tf).unwrap();
        let pad = Padding::Matlab.len(&tf);
        assert_eq!(run::<1, Portable<1>>(&prepared, &refs, &[], pad, Keep::ALL), dispatched);
        assert_eq!(run::<4, Portable<4>>(&prepared, &refs, &[], pad, Keep::ALL), dispatched);
        assert_eq!(run::<8, Portable<8>>(&prepared, &refs, &[], pad, Keep::ALL), dispatched);
        // The kept samples are the full result's.
        let keep = Keep { start: 3, step: 10 };
        let picked = run::<8, Portable<8>>(&prepared, &refs, &[], pad, keep);
        for (p, d) in picked.iter().zip(&dispatched) {
            assert_eq!(p, &d[3..].iter().step_by(10).copied().collect::<Vec<_>>());
        }
        // Sections: the cascade in one sweep against one pass per section.
        let sos = cheby1_sos(8, 0.05, 0.04).unwrap();
        let all = sosfiltfilt_many(&sos, &refs, Padding::Matlab).unwrap();
        let prepared = crate::signal::filtfilt::prepare_sos(&sos);
        let pad = 3 * 2 * sos.len();
        let Prepared::Sos { sections, zi, level } = &prepared else { unreachable!() };
        for (x, d) in refs.iter().zip(&all) {
            let mut e: Vec<[f64; 1]> = vec![[0.0]; x.len() + 2 * pad];
            let len = e.len();
            extend_lanes(&mut e, &[x], pad, 0..len);
            for reverse in [false, true] {
                let x0 = if reverse { e[len - 1][0] } else { e[0][0] };
                for (k, q) in sections.iter().enumerate() {
                    cascade_fixed::<1, 1, Portable<1>>(&mut e, std::slice::from_ref(q), &mut [[[zi[k][0] * level[k] * x0], [zi[k][1] * level[k] * x0]]], reverse);
                }
            }
            assert_eq!(&e[pad..pad + x.len()].iter().map(|v| v[0]).collect::<Vec<_>>(), d);
        }
        assert_eq!(run::<1, Portable<1>>(&prepared, &refs, &[], pad, Keep::ALL), all);
        assert_eq!(run::<8, Portable<8>>(&prepared, &refs, &[], pad, Keep::ALL), all);
    }

    /// The tiled filling of the lanes, with and without masks, at every width the machine
    /// runs: the values of the one-lane filling of zeroed copies, bit for bit (signals whose
    /// length is no multiple of a tile, a partial last chunk, masks on some signals only,
    /// runs of masked samples across tiles and blocks, negative zeros and a NaN kept).
    #[test]
    fn tiled_lanes_fill_as_the_sample_by_sample_copy_does() {
        let mut xs = signals(19, 1037);
        xs[2][5] = -0.0;
        xs[4][600] = f64::NAN;
        let masks: Vec<Vec<bool>> = (0..19).map(|s| (0..1037).map(|k| (k / (7 + s)) % 3 == 0 || k % 11 == s % 11).collect()).collect();
        let zero: Vec<Option<&[bool]>> = (0..19).map(|s| (s % 4 != 1).then_some(masks[s].as_slice())).collect();
        let copies: Vec<Vec<f64>> = xs.iter().zip(&zero).map(|(x, z)| x.iter().enumerate().map(|(k, v)| if z.is_some_and(|z| z[k]) { 0.0 } else { *v }).collect()).collect();
        let (refs, crefs): (Vec<&[f64]>, Vec<&[f64]>) = (xs.iter().map(|x| x.as_slice()).collect(), copies.iter().map(|x| x.as_slice()).collect());
        let tf = cheby1(8, 0.05, 0.1).unwrap();
        let prepared = crate::signal::filtfilt::prepare_tf(&tf).unwrap();
        let pad = Padding::Matlab.len(&tf);
        let bits = |v: Vec<Vec<f64>>| -> Vec<Vec<u64>> { v.into_iter().map(|x| x.into_iter().map(f64::to_bits).collect()).collect() };
        let expected = bits(run::<1, Portable<1>>(&prepared, &crefs, &[], pad, Keep::ALL));
        assert_eq!(bits(run::<1, Portable<1>>(&prepared, &refs, &zero, pad, Keep::ALL)), expected);
        assert_eq!(bits(run::<4, Portable<4>>(&prepared, &refs, &zero, pad, Keep::ALL)), expected);
        assert_eq!(bits(run::<8, Portable<8>>(&prepared, &refs, &zero, pad, Keep::ALL)), expected);
        assert_eq!(bits(run::<8, Portable<8>>(&prepared, &crefs, &[], pad, Keep::ALL)), expected);
        assert_eq!(bits(filtfilt_lanes(&prepared, &refs, &zero, pad, Keep::ALL, 2)), expected);
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has just been found to support AVX2.
                assert_eq!(bits(unsafe { run_avx2(&prepared, &refs, &zero, pad, Keep::ALL) }), expected);
            }
            if std::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has just been found to support AVX-512F.
                assert_eq!(bits(unsafe { run_avx512(&prepared, &refs, &zero, pad, Keep::ALL) }), expected);
            }
        }
    }
}
