//! Writing a large output that will not be read again soon: non-temporal stores, which go
//! to memory without first reading each cache line and without evicting the caches. On this
//! project's machine, 400 MB are written in 12.5 ms this way against 41 ms with plain copies
//! (2 threads; NOTES.md, issue 15).

/// Copy `src` into `dst` (same length) with non-temporal stores (the widest the CPU has): plain
/// stores up to the first 64-byte boundary of `dst`, then whole lines, then the tail.
/// Call [`fence`] before another thread reads `dst`.
#[inline]
pub fn copy_streaming(dst: &mut [f64], src: &[f64]) {
    assert_eq!(dst.len(), src.len(), "copy_streaming: lengths differ");
    let misaligned = (dst.as_ptr() as usize % 64) / 8;
    let head = if misaligned == 0 { 0 } else { (8 - misaligned).min(dst.len()) };
    // An f64 slice is 8-byte aligned, so `head` doubles reach the boundary.
    dst[..head].copy_from_slice(&src[..head]);
    let body = (dst.len() - head) / 8 * 8;
    let (d, s) = (&mut dst[head..head + body], &src[head..head + body]);
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F; `d` starts on a 64-byte boundary, whole lines.
            unsafe { x86::lines_avx512(d, s) }
        } else if std::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX; `d` is 64-byte (so 32-byte) aligned.
            unsafe { x86::lines_avx(d, s) }
        } else {
            // SAFETY: SSE2 is part of x86-64; `d` is 16-byte aligned.
            unsafe { x86::lines_sse2(d, s) }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    d.copy_from_slice(s);
    dst[head + body..].copy_from_slice(&src[head + body..]);
}

/// Order the non-temporal stores of this thread before what follows (they are weakly
/// ordered otherwise).
#[inline]
pub fn fence() {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE is part of x86-64.
    unsafe {
        std::arch::x86_64::_mm_sfence()
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn lines_avx512(d: &mut [f64], s: &[f64]) {
        for (dl, sl) in d.chunks_exact_mut(8).zip(s.chunks_exact(8)) {
            _mm512_stream_pd(dl.as_mut_ptr(), _mm512_loadu_pd(sl.as_ptr()));
        }
    }

    #[target_feature(enable = "avx")]
    pub(super) unsafe fn lines_avx(d: &mut [f64], s: &[f64]) {
        for (dl, sl) in d.chunks_exact_mut(4).zip(s.chunks_exact(4)) {
            _mm256_stream_pd(dl.as_mut_ptr(), _mm256_loadu_pd(sl.as_ptr()));
        }
    }

    pub(super) unsafe fn lines_sse2(d: &mut [f64], s: &[f64]) {
        for (dl, sl) in d.chunks_exact_mut(2).zip(s.chunks_exact(2)) {
            _mm_stream_pd(dl.as_mut_ptr(), _mm_loadu_pd(sl.as_ptr()));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_element_is_copied_at_any_alignment() {
        let src: Vec<f64> = (0..1000).map(|i| i as f64 * 0.5 - 3.0).collect();
        for offset in 0..9 {
            for len in [0, 1, 7, 8, 9, 63, 64, 65, 500] {
                let mut dst = vec![f64::NAN; 1100];
                copy_streaming(&mut dst[offset..offset + len], &src[..len]);
                fence();
                assert_eq!(&dst[offset..offset + len], &src[..len], "offset {offset} len {len}");
                assert!(dst[..offset].iter().chain(&dst[offset + len..]).all(|v| v.is_nan()));
            }
        }
    }
}
