//! Running a loop-heavy function compiled for the widest vector instructions the CPU has,
//! chosen at run time (AVX-512, then AVX2, else the build's baseline). The function is
//! inlined into a copy compiled with those features, so loops over contiguous series that
//! the compiler vectorises use the wider registers. Results are bit-identical across
//! the copies: Rust never fuses a multiply and an add on its own, nor reorders sums.

/// `f()` compiled for the widest vector unit present. `f` should be a closure marked
/// `#[inline(always)]` over functions that are too, or it runs at the baseline width.
#[inline(always)]
pub fn widest<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has just been found to support AVX-512F.
            return unsafe { on_avx512(f) };
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has just been found to support AVX2.
            return unsafe { on_avx2(f) };
        }
    }
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn on_avx512<R>(f: impl FnOnce() -> R) -> R {
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn on_avx2<R>(f: impl FnOnce() -> R) -> R {
    f()
}
