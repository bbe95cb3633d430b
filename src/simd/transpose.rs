//! From lanes to rows: `m` entries of `L` lanes (entry-major, as a lane kernel computes them)
//! into `L` rows of `m` values (state-major, as a batch's output is laid out). The compiler
//! turns the plain loop into spills and scalar moves, so the 8 x 8 (AVX-512) and 4 x 4 (AVX)
//! block transposes are written with intrinsics; other widths take the plain loop. A block
//! whose lanes are all `+0.0` (a structural zero of a regressor) is stored without shuffles.

use super::F64s;

/// `rows[l * m + k] = lanes[k].0[l]` for `m = lanes.len()`. With `stream`, the rows are
/// written with non-temporal stores (see [`copy_streaming`](super::copy_streaming)): the
/// blocks are shifted so that each row's stores fall on 64-byte lines, which works for any
/// `rows` when `m` is a multiple of 8 (all rows then share one offset within a line); for
/// other `m` the values go through `scratch` (grown to `L m` values when needed) and
/// [`copy_streaming`](super::copy_streaming). Call [`fence`](super::fence) after the last
/// streamed block.
#[inline]
pub fn lanes_to_rows<const L: usize>(lanes: &[F64s<L>], rows: &mut [f64], stream: bool, scratch: &mut Vec<f64>) {
    let m = lanes.len();
    assert_eq!(rows.len(), L * m, "lanes_to_rows: {} rows of {m} do not fit {} values", L, rows.len());
    if !stream {
        transpose(lanes, rows, 0, false);
        return;
    }
    if m.is_multiple_of(8) {
        // Entries before `start` end the line that the previous row began.
        let start = (8 - (rows.as_ptr() as usize % 64) / 8) % 8;
        if transpose(lanes, rows, start, true) {
            return;
        }
    }
    scratch.resize(L * m, 0.0);
    transpose(lanes, scratch, 0, false);
    super::copy_streaming(rows, scratch);
}

/// The first `rows.len() / m` lanes only (a batch's short last block), by plain stores.
#[inline]
pub fn lanes_to_first_rows<const L: usize>(lanes: &[F64s<L>], rows: &mut [f64]) {
    let m = lanes.len();
    if m == 0 {
        return;
    }
    assert!(rows.len() % m == 0 && rows.len() / m <= L, "lanes_to_first_rows: {} values are not whole rows of {m} within {L} lanes", rows.len());
    for (l, row) in rows.chunks_exact_mut(m).enumerate() {
        for (d, x) in row.iter_mut().zip(lanes) {
            *d = x.0[l];
        }
    }
}

/// Entries `start..` in blocks of 8 by intrinsics where this width has them, the rest by
/// plain stores. With `stream` (the caller has checked that every row's blocks then start on
/// a 64-byte boundary) returns false, having written nothing, when there are no intrinsics.
#[inline]
fn transpose<const L: usize>(lanes: &[F64s<L>], rows: &mut [f64], start: usize, stream: bool) -> bool {
    let m = lanes.len();
    let start = start.min(m);
    let end = start + (m - start) / 8 * 8;
    let mut done = false;
    #[cfg(target_arch = "x86_64")]
    {
        if L == 8 && std::is_x86_feature_detected!("avx512f") {
            // SAFETY: AVX-512F is present; `F64s<8>` is `[f64; 8]` (repr(transparent)), so
            // `lanes` is `8 m` contiguous doubles; every store is below `8 m` in `rows`, and
            // on a line when streaming (checked by the caller).
            unsafe { x86::blocks8(lanes.as_ptr() as *const f64, m, start, end, rows.as_mut_ptr(), stream) };
            done = true;
        } else if L == 4 && std::is_x86_feature_detected!("avx") {
            // SAFETY: as above with AVX and `F64s<4>`.
            unsafe { x86::blocks4(lanes.as_ptr() as *const f64, m, start, end, rows.as_mut_ptr(), stream) };
            done = true;
        }
    }
    if !done && stream {
        return false;
    }
    let plain = if done { [0..start, end..m] } else { [0..m, m..m] };
    for k in plain.into_iter().flatten() {
        for l in 0..L {
            rows[l * m + k] = lanes[k].0[l];
        }
    }
    true
}

#[cfg(target_arch = "x86_64")]
pub(crate) mod x86 {
    use std::arch::x86_64::*;

    /// The 8 x 8 transpose of eight registers: entry `l` of result `i` is entry `i` of `r[l]`.
    ///
    /// # Safety
    /// Only for code compiled with AVX-512F on a CPU that has it.
    #[inline(always)]
    pub(crate) unsafe fn transpose8(r: [__m512d; 8]) -> [__m512d; 8] {
        // Pairs of entries within 128-bit lanes, then 128-bit lanes gathered twice.
        let t: [__m512d; 8] = std::array::from_fn(|i| {
            let (a, b) = (r[i / 2 * 2], r[i / 2 * 2 + 1]);
            if i % 2 == 0 { _mm512_unpacklo_pd(a, b) } else { _mm512_unpackhi_pd(a, b) }
        });
        // t[0] = (r0,r1) of lanes 0 2 4 6; t[1] of lanes 1 3 5 7; t[2], t[3] for (r2,r3)...
        let u0 = _mm512_shuffle_f64x2::<0x88>(t[0], t[2]);
        let u1 = _mm512_shuffle_f64x2::<0xDD>(t[0], t[2]);
        let u2 = _mm512_shuffle_f64x2::<0x88>(t[1], t[3]);
        let u3 = _mm512_shuffle_f64x2::<0xDD>(t[1], t[3]);
        let v0 = _mm512_shuffle_f64x2::<0x88>(t[4], t[6]);
        let v1 = _mm512_shuffle_f64x2::<0xDD>(t[4], t[6]);
        let v2 = _mm512_shuffle_f64x2::<0x88>(t[5], t[7]);
        let v3 = _mm512_shuffle_f64x2::<0xDD>(t[5], t[7]);
        [
            _mm512_shuffle_f64x2::<0x88>(u0, v0),
            _mm512_shuffle_f64x2::<0x88>(u2, v2),
            _mm512_shuffle_f64x2::<0x88>(u1, v1),
            _mm512_shuffle_f64x2::<0x88>(u3, v3),
            _mm512_shuffle_f64x2::<0xDD>(u0, v0),
            _mm512_shuffle_f64x2::<0xDD>(u2, v2),
            _mm512_shuffle_f64x2::<0xDD>(u1, v1),
            _mm512_shuffle_f64x2::<0xDD>(u3, v3),
        ]
    }

    /// The 4 x 4 transpose of four registers (AVX).
    ///
    /// # Safety
    /// Only for code compiled with AVX on a CPU that has it.
    #[inline(always)]
    pub(crate) unsafe fn transpose4(r: [__m256d; 4]) -> [__m256d; 4] {
        let (t0, t1) = (_mm256_unpacklo_pd(r[0], r[1]), _mm256_unpackhi_pd(r[0], r[1]));
        let (t2, t3) = (_mm256_unpacklo_pd(r[2], r[3]), _mm256_unpackhi_pd(r[2], r[3]));
        [
            _mm256_permute2f128_pd::<0x20>(t0, t2),
            _mm256_permute2f128_pd::<0x20>(t1, t3),
            _mm256_permute2f128_pd::<0x31>(t0, t2),
            _mm256_permute2f128_pd::<0x31>(t1, t3),
        ]
    }

    /// Blocks of 8 entries x 8 lanes for entries `start..end` (a multiple of 8 long).
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn blocks8(src: *const f64, m: usize, start: usize, end: usize, dst: *mut f64, stream: bool) {
        let store = |p: *mut f64, x: __m512d| if stream { _mm512_stream_pd(p, x) } else { _mm512_storeu_pd(p, x) };
        for k in (start..end).step_by(8) {
            let r: [__m512d; 8] = std::array::from_fn(|i| _mm512_loadu_pd(src.add((k + i) * 8)));
            let any = r.iter().fold(_mm512_setzero_si512(), |acc, x| _mm512_or_si512(acc, _mm512_castpd_si512(*x)));
            if _mm512_test_epi64_mask(any, any) == 0 {
                for l in 0..8 {
                    store(dst.add(l * m + k), _mm512_setzero_pd());
                }
                continue;
            }
            let lanes = transpose8(r);
            for (l, x) in lanes.into_iter().enumerate() {
                store(dst.add(l * m + k), x);
            }
        }
    }

    /// Blocks of 4 entries x 4 lanes for entries `start..end` (a multiple of 8 long).
    #[target_feature(enable = "avx")]
    pub(super) unsafe fn blocks4(src: *const f64, m: usize, start: usize, end: usize, dst: *mut f64, stream: bool) {
        let store = |p: *mut f64, x: __m256d| if stream { _mm256_stream_pd(p, x) } else { _mm256_storeu_pd(p, x) };
        for k in (start..end).step_by(4) {
            let r: [__m256d; 4] = std::array::from_fn(|i| _mm256_loadu_pd(src.add((k + i) * 4)));
            let any = _mm256_or_pd(_mm256_or_pd(r[0], r[1]), _mm256_or_pd(r[2], r[3]));
            if _mm256_testz_si256(_mm256_castpd_si256(any), _mm256_castpd_si256(any)) == 1 {
                for l in 0..4 {
                    store(dst.add(l * m + k), _mm256_setzero_pd());
                }
                continue;
            }
            let lanes = transpose4(r);
            for (l, x) in lanes.into_iter().enumerate() {
                store(dst.add(l * m + k), x);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check<const L: usize>() {
        for m in [0, 1, 7, 8, 9, 16, 63, 64, 504, 509] {
            // Zero blocks (entries 8..16 and 24..32) among the others, and a negative zero.
            let value = |k: usize, l: usize| if (8..16).contains(&k) || (24..32).contains(&k) { 0.0 } else if k == 40 { -0.0 } else { (k * 100 + l) as f64 };
            let lanes: Vec<F64s<L>> = (0..m).map(|k| F64s(std::array::from_fn(|l| value(k, l)))).collect();
            for stream in [false, true] {
                for offset in [0, 1, 2, 3, 7, 8] {
                    let mut buf = vec![f64::NAN; L * m + 16];
                    let start = (8 - (buf.as_ptr() as usize % 64) / 8) % 8 + offset;
                    let mut scratch = Vec::new();
                    lanes_to_rows(&lanes, &mut buf[start..start + L * m], stream, &mut scratch);
                    crate::simd::fence();
                    for l in 0..L {
                        for k in 0..m {
                            let got = buf[start + l * m + k];
                            assert_eq!(got.to_bits(), value(k, l).to_bits(), "L {L} m {m} stream {stream} offset {offset} lane {l} entry {k}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_short_block_writes_its_first_rows_only() {
        let lanes: Vec<F64s<8>> = (0..13).map(|k| F64s(std::array::from_fn(|l| (k * 10 + l) as f64))).collect();
        for count in 0..=8 {
            let mut rows = vec![f64::NAN; count * 13];
            lanes_to_first_rows(&lanes, &mut rows);
            assert!((0..count).all(|l| (0..13).all(|k| rows[l * 13 + k] == (k * 10 + l) as f64)));
        }
    }

    #[test]
    fn every_width_transposes_every_entry() {
        check::<8>();
        check::<4>();
        check::<2>();
    }
}
