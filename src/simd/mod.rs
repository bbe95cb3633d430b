//! Vector-width helpers: run-time dispatch to the widest instructions ([`widest`] for one
//! loop, [`dispatch`] for a kernel written over `L` lanes), the lane type [`F64s`] and its
//! functions ([`sin_cos`], [`sin_cos_slice`], [`atan_slice`]), and cache-bypassing output stores ([`copy_streaming`]).
//!
//! [`widest`] runs a loop-heavy function compiled for the widest vector instructions the CPU
//! has, chosen at run time (AVX-512, then AVX2, else the build's baseline). The function is
//! inlined into a copy compiled with those features, so loops over contiguous series that
//! the compiler vectorises use the wider registers. Results are bit-identical across
//! the copies: Rust never fuses a multiply and an add on its own, nor reorders sums.

/// `f()` compiled for the widest vector unit present. `f` should be a closure marked
/// `#[inline(always)]` over functions that are too, or it runs at the baseline width.
#[inline(always)]
pub fn widest<R>(f: impl FnOnce() -> R) -> R {
    /// A closure as a kernel that ignores its lane count.
    struct Plain<F>(F);
    impl<R, F: FnOnce() -> R> LaneKernel for Plain<F> {
        type Output = R;
        #[inline(always)]
        fn run<const L: usize>(self) -> R {
            (self.0)()
        }
    }
    dispatch(Plain(f))
}

mod atan;
mod lanes;
mod stream;
pub(crate) mod transpose;
mod trig;

pub use atan::atan_slice;
pub use lanes::{F64s, V3s};
pub use stream::{copy_streaming, fence};
pub use transpose::{lanes_to_first_rows, lanes_to_rows};
pub use trig::{sin_cos, sin_cos_slice};

/// Work written once for any lane count `L` (several independent problems side by side in
/// one register), run by [`dispatch`] at the widest width the CPU has.
pub trait LaneKernel {
    type Output;
    /// The work on `L` lanes. Implementations mark it `#[inline(always)]`, and everything it
    /// calls too, so that it is compiled with the dispatcher's target features.
    fn run<const L: usize>(self) -> Self::Output;
}

/// Run `k` at 8 lanes on AVX-512, 4 lanes on AVX2, else 4 lanes at the build's baseline.
/// The lane count changes how many problems share a register, not the arithmetic of each
/// lane, so every width gives the same bits.
#[inline(always)]
pub fn dispatch<K: LaneKernel>(k: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has just been found to support AVX-512F.
            return unsafe { run_avx512(k) };
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has just been found to support AVX2.
            return unsafe { run_avx2(k) };
        }
    }
    k.run::<4>()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn run_avx512<K: LaneKernel>(k: K) -> K::Output {
    k.run::<8>()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_avx2<K: LaneKernel>(k: K) -> K::Output {
    k.run::<4>()
}

/// Distance in units in the last place: how many doubles lie between `a` and `b` (the lane
/// functions' accuracy tests).
#[cfg(test)]
pub(crate) fn ulps(a: f64, b: f64) -> u64 {
    let key = |v: f64| {
        let b = v.to_bits() as i64;
        if b < 0 { i64::MIN - b } else { b }
    };
    key(a).abs_diff(key(b))
}
