//! `atan` of every lane at once: the smooth Coulomb column `(2/pi) atan(alpha qd)` of the
//! controller's regressor takes one per joint, and libm's costs 12 ns for the large arguments
//! `alpha qd` it gets (alpha = 1000), 7 % of an IDIM-ILIC control step (`perf`,
//! NOTES.md issue 15). No maintained crate offers an `f64` lane `atan` on stable Rust.
//!
//! Method (fdlibm's `s_atan.c`, its published coefficients): `|x|` is reduced to `|t| <=
//! 7/16` by one of `t = x`, `(2x - 1)/(2 + x)`, `(x - 1)/(x + 1)`, `(x - 1.5)/(1 + 1.5x)`,
//! `-1/x` after the interval it falls in, so that `atan x = atan(c) + atan t` with `c` one
//! of 0, 1/2, 1, 3/2, infinity; `atan t` is an odd minimax polynomial of degree 23. In lanes
//! the four reductions are one expression `(a x - b)/(c + d x)` whose coefficients each lane
//! picks by its interval (with each lane's values the same operations as fdlibm's branch),
//! and `atan(c)` is carried as two doubles. Accuracy: within 1 ulp of the correctly rounded
//! value (checked against `f64::atan` below). Lanes of `|x| >= 2^66`, or not finite, are
//! computed by `f64::atan`; `|x| < 2^-27` returns `x` as fdlibm does.
//!
//! Only [`atan_slice`] is public: every caller, whatever its own target features, runs the
//! same two compiled copies (AVX2 and the baseline), which the tests check bit for bit.

// The coefficients are quoted as fdlibm publishes them (21 significant digits).
#![allow(clippy::excessive_precision)]

use super::F64s;

/// `atan(c)` for `c = 1/2, 1, 3/2, infinity` in two doubles, and 0 for the unreduced lanes.
const ATAN_HI: [f64; 5] = [0.0, 4.636_476_090_008_060_935_15e-1, 7.853_981_633_974_482_789_99e-1, 9.827_937_232_473_290_540_82e-1, 1.570_796_326_794_896_558_00e0];
const ATAN_LO: [f64; 5] = [0.0, 2.269_877_745_296_168_709_24e-17, 3.061_616_997_868_383_017_93e-17, 1.390_331_103_123_099_845_16e-17, 6.123_233_995_736_766_035_87e-17];
/// The reduction `t = (a x - b) / (c + d x)` of each interval, as `[a, b, c, d]`.
const REDUCTION: [[f64; 4]; 5] = [[1.0, 0.0, 1.0, 0.0], [2.0, 1.0, 2.0, 1.0], [1.0, 1.0, 1.0, 1.0], [1.0, 1.5, 1.0, 1.5], [0.0, 1.0, 0.0, 1.0]];
/// The intervals' upper ends: `7/16, 11/16, 19/16, 39/16`.
const BOUNDS: [f64; 4] = [0.4375, 0.6875, 1.1875, 2.4375];
const AT: [f64; 11] = [
    3.333_333_333_333_293_180_27e-1,
    -1.999_999_999_987_648_324_76e-1,
    1.428_571_427_250_346_637_11e-1,
    -1.111_111_040_546_235_578_80e-1,
    9.090_887_133_436_506_561_96e-2,
    -7.691_876_205_044_829_994_95e-2,
    6.661_073_137_387_531_206_69e-2,
    -5.833_570_133_790_573_486_45e-2,
    4.976_877_994_615_932_360_17e-2,
    -3.653_157_274_421_691_552_70e-2,
    1.628_582_011_536_578_236_23e-2,
];
/// `2^-27` and `2^66`: below, `atan x = x` in doubles; above, the scalar path.
const TINY: f64 = 7.450_580_596_923_828_125e-9;
const HUGE: f64 = 7.378_697_629_483_820_646_4e19;

/// `atan x` lane by lane. Called only through [`atan_slice`]'s two functions, compiled
/// once here: inlined into an AVX-512 kernel of another crate (the batch regressor in
/// `tests/suite/batch.rs`), the same code gave wrong values (`atan 45 = 2.75`) that vanished
/// when a print was added, a miscompilation this project did not pin down (NOTES.md).
#[inline(always)]
fn atan<const L: usize>(x: F64s<L>) -> F64s<L> {
    let ax = x.map(f64::abs);
    // Each lane's interval's coefficients `[a, b, c, d, atan hi, atan lo]`, blended from the
    // first row up as the lane passes each bound, with bit masks: no branch per lane.
    let mut coef: [[u64; L]; 6] = std::array::from_fn(|k| [row(0)[k].to_bits(); L]);
    for (i, bound) in BOUNDS.iter().enumerate() {
        let next = row(i + 1);
        let past: [u64; L] = std::array::from_fn(|l| 0u64.wrapping_sub((ax.0[l] >= *bound) as u64));
        for (k, field) in coef.iter_mut().enumerate() {
            let v = next[k].to_bits();
            for l in 0..L {
                field[l] = (v & past[l]) | (field[l] & !past[l]);
            }
        }
    }
    let [ca, cb, cc, cd, hi, lo] = coef.map(F64s::<L>::from_bits);
    let t = (ca * ax - cb) / (cc + cd * ax);
    let z = t * t;
    let w = z * z;
    let s1 = z * (splat::<L>(AT[0]) + w * (splat::<L>(AT[2]) + w * (splat::<L>(AT[4]) + w * (splat::<L>(AT[6]) + w * (splat::<L>(AT[8]) + w * splat::<L>(AT[10]))))));
    let s2 = w * (splat::<L>(AT[1]) + w * (splat::<L>(AT[3]) + w * (splat::<L>(AT[5]) + w * (splat::<L>(AT[7]) + w * splat::<L>(AT[9])))));
    // fdlibm's `atanhi - ((t (s1 + s2) - atanlo) - t)`; with `hi = lo = 0` it is exactly its
    // `t - t (s1 + s2)` for the unreduced lanes.
    let magnitude = hi - ((t * (s1 + s2) - lo) - t);
    let (xb, mb) = (x.to_bits(), magnitude.to_bits());
    let sign = 1u64 << 63;
    let mut out = F64s::from_bits(std::array::from_fn(|l| {
        // `|x| < 2^-27` is `x` itself (its sign included, as for `-0`).
        let tiny = 0u64.wrapping_sub((ax.0[l] < TINY) as u64);
        (xb[l] & tiny) | (((mb[l] & !sign) | (xb[l] & sign)) & !tiny)
    }));
    // NaN and infinities fail the comparison too, and take the scalar path.
    let wide = ax.0.iter().fold(false, |w, v| w | !(*v < HUGE));
    if wide {
        for l in 0..L {
            if !(ax.0[l] < HUGE) {
                out.0[l] = x.0[l].atan();
            }
        }
    }
    out
}

/// Row `i` of the intervals' coefficients: the reduction `[a, b, c, d]`, then `atan(c)`.
#[inline(always)]
fn row(i: usize) -> [f64; 6] {
    let [a, b, c, d] = REDUCTION[i];
    [a, b, c, d, ATAN_HI[i], ATAN_LO[i]]
}

#[inline(always)]
fn splat<const L: usize>(v: f64) -> F64s<L> {
    F64s::splat(v)
}

/// Lanes per register for [`atan_slice`], as for [`sin_cos_slice`](super::sin_cos_slice).
const SLICE_LANES: usize = 4;

/// `atan(scale x[i])` of every entry into `out` (of `x`'s length), four at a time in one
/// vector register: AVX2 when the CPU has it, else the build's baseline (the same bits).
///
/// # Panics
/// When the slices differ in length.
#[inline]
pub fn atan_slice(scale: f64, x: &[f64], out: &mut [f64]) {
    assert_eq!(x.len(), out.len(), "atan_slice: slice lengths differ");
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has just been found to support AVX2.
            return unsafe { atan_slice_avx2(scale, x, out) };
        }
    }
    atan_chunks(scale, x, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn atan_slice_avx2(scale: f64, x: &[f64], out: &mut [f64]) {
    atan_chunks(scale, x, out)
}

#[inline(always)]
fn atan_chunks(scale: f64, x: &[f64], out: &mut [f64]) {
    let n = x.len();
    let mut i = 0;
    // Two registers per round, in straight-line code: their latency-bound chains overlap.
    while i + SLICE_LANES < n {
        let (a, b) = (atan(load_scaled(scale, x, i)), atan(load_scaled(scale, x, i + SLICE_LANES)));
        store_lanes(a, out, i);
        store_lanes(b, out, i + SLICE_LANES);
        i += 2 * SLICE_LANES;
    }
    if i < n {
        store_lanes(atan(load_scaled(scale, x, i)), out, i);
    }
}

/// `scale x[i..i + 4]` as a register, zeros past the end (element by element, as
/// [`sin_cos_slice`](super::sin_cos_slice) loads).
#[inline(always)]
fn load_scaled(scale: f64, x: &[f64], i: usize) -> F64s<SLICE_LANES> {
    F64s(std::array::from_fn(|l| if i + l < x.len() { scale * x[i + l] } else { 0.0 }))
}

#[inline(always)]
fn store_lanes(v: F64s<SLICE_LANES>, out: &mut [f64], i: usize) {
    for l in 0..SLICE_LANES.min(out.len() - i) {
        out[i + l] = v.0[l];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::ulps;

    #[test]
    fn lanes_agree_with_the_scalar_atan_to_one_ulp() {
        let mut worst = 0u64;
        let mut check = |x: f64| {
            let xs = [x, -x, x * 0.5, x * 3.0];
            let got = atan(F64s::<4>(xs));
            for (l, v) in xs.into_iter().enumerate() {
                let d = ulps(got.0[l], v.atan());
                assert!(d <= 1, "atan({v:e}) = {:e}, libm {:e} ({d} ulp)", got.0[l], v.atan());
                worst = worst.max(d);
            }
        };
        // Every interval and its bounds, densely, then out to 2^66 geometrically.
        for i in 0..400_000 {
            check(3.0 * (i as f64) / 400_000.0);
        }
        let mut v = 1e-12;
        while v < 1e21 {
            check(v);
            v *= 1.000_37;
        }
        for b in BOUNDS {
            for v in [b, f64::from_bits(b.to_bits() - 1), f64::from_bits(b.to_bits() + 1)] {
                check(v);
            }
        }
        for v in [0.0, 5e-324, 1e-300, TINY, f64::from_bits(TINY.to_bits() - 1), HUGE, f64::from_bits(HUGE.to_bits() - 1), 1e300, f64::MAX] {
            check(v);
        }
        assert!(worst <= 1);
    }

    #[test]
    fn special_lanes_keep_their_sign_and_take_the_scalar_path() {
        let got = atan(F64s::<4>([-0.0, 0.0, f64::INFINITY, f64::NEG_INFINITY]));
        assert!(got.0[0] == 0.0 && got.0[0].is_sign_negative() && got.0[1].is_sign_positive());
        assert_eq!((got.0[2], got.0[3]), (std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2));
        assert!(atan(F64s::<4>([f64::NAN, 1.0, 2.0, 3.0])).0[0].is_nan());
    }

    #[test]
    fn a_slice_gets_the_lanes_values_at_any_length() {
        for len in 0..=11 {
            let x: Vec<f64> = (0..len).map(|i| (i as f64 * 0.37 - 2.0) * 0.01).collect();
            let mut out = vec![f64::NAN; len];
            atan_slice(1000.0, &x, &mut out);
            let mut base = vec![f64::NAN; len];
            atan_chunks(1000.0, &x, &mut base);
            for i in 0..len {
                let one = atan(F64s::<4>([1000.0 * x[i], 0.0, 0.0, 0.0])).0[0];
                assert_eq!(out[i].to_bits(), one.to_bits(), "length {len}, entry {i}");
                assert_eq!(base[i].to_bits(), one.to_bits());
            }
        }
    }
}
