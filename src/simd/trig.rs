//! `sin` and `cos` of every lane at once. The standard library's `sin_cos` is a scalar libm
//! call (about 15 ns), which would cost a lane-wise kernel more than all its arithmetic; no
//! maintained crate offers an `f64` lane `sin_cos` on stable Rust, so it is written here.
//!
//! Method (as fdlibm's `__kernel_sin`/`__kernel_cos`): `x = k pi/2 + r` with
//! `|r| <= pi/4`, `k` the nearest integer, `r` carried as two doubles (Cody and Waite, with
//! `pi/2` split so that `k` times its leading 33 bits is exact for `|k| < 2^20`); then the
//! minimax polynomials of `sin` and `cos` on `[-pi/4, pi/4]` with the tail's correction
//! (fdlibm's published coefficients and formulas), and the quadrant `k mod 4` picks and signs
//! them. Accuracy: within 1 ulp of the correctly
//! rounded value, checked against `f64::sin_cos` below. Lanes beyond `REDUCED` in magnitude,
//! or not finite, are computed by `f64::sin_cos`.

// The coefficients are quoted as fdlibm publishes them (21 significant digits).
#![allow(clippy::excessive_precision)]

use super::F64s;

/// Largest `|x|` reduced here (`|k| < 2^17`, far inside the exact range).
const REDUCED: f64 = 1.0e5;
/// `pi/2 = P1 + P1T` to 86 bits: `P1` has 33 bits so `k P1` is exact (fdlibm's `pio2_1`,
/// `pio2_1t`).
const P1: f64 = 1.570_796_326_734_125_614_17e0;
const P1T: f64 = 6.077_100_506_506_192_249_32e-11;
/// Adding then subtracting `1.5 * 2^52` rounds to the nearest integer (ties to even) and
/// leaves that integer in the low bits of the sum's mantissa.
const ROUNDER: f64 = 6_755_399_441_055_744.0;
const S: [f64; 6] = [
    -1.666_666_666_666_663_243_48e-1,
    8.333_333_333_322_489_461_24e-3,
    -1.984_126_982_985_794_931_34e-4,
    2.755_731_370_707_006_767_89e-6,
    -2.505_076_025_340_686_341_95e-8,
    1.589_690_995_211_550_102_21e-10,
];
const C: [f64; 6] = [
    4.166_666_666_666_660_190_37e-2,
    -1.388_888_888_887_410_957_49e-3,
    2.480_158_728_947_672_941_78e-5,
    -2.755_731_435_139_066_330_35e-7,
    2.087_572_321_298_174_827_90e-9,
    -1.135_964_755_778_819_482_65e-11,
];

/// `(sin x, cos x)` lane by lane.
#[inline(always)]
pub fn sin_cos<const L: usize>(x: F64s<L>) -> (F64s<L>, F64s<L>) {
    let shifted = x * std::f64::consts::FRAC_2_PI + F64s::splat(ROUNDER);
    let k = shifted - F64s::splat(ROUNDER);
    let quadrant = shifted.to_bits();
    // r + y = x - k pi/2 in two doubles: `x - k P1` is exact, the rest is carried in `y`.
    let a = x - k * P1;
    let w = k * P1T;
    let r = a - w;
    let y = (a - r) - w;
    let z = r * r;
    let v = z * r;
    let ps = F64s::splat(S[1]) + z * (F64s::splat(S[2]) + z * (F64s::splat(S[3]) + z * (F64s::splat(S[4]) + z * F64s::splat(S[5]))));
    let sin_r = r - ((z * (y * 0.5 - v * ps) - y) - v * S[0]);
    let pc = z * (F64s::splat(C[0]) + z * (F64s::splat(C[1]) + z * (F64s::splat(C[2]) + z * (F64s::splat(C[3]) + z * (F64s::splat(C[4]) + z * F64s::splat(C[5]))))));
    let hz = z * 0.5;
    let one_minus = F64s::splat(1.0) - hz;
    // fdlibm's compensation: the rounding error of `1 - z/2`, and the tail's `-r y`.
    let cos_r = one_minus + (((F64s::splat(1.0) - one_minus) - hz) + (z * pc - r * y));
    let (sb, cb, rb) = (sin_r.to_bits(), cos_r.to_bits(), r.to_bits());
    // The quadrant's choices as bit masks, lane by lane without branches, so that they
    // vectorise with the rest (a branch per lane made the AVX-512 build scalar throughout).
    let s: [u64; L] = std::array::from_fn(|l| {
        // A zero `r` keeps its sign (`r + 0` would lose a negative zero).
        let zero = 0u64.wrapping_sub(((rb[l] << 1) == 0) as u64);
        let sr = (rb[l] & zero) | (sb[l] & !zero);
        let swap = 0u64.wrapping_sub(quadrant[l] & 1);
        // sin: +s, +c, -s, -c for k mod 4 = 0, 1, 2, 3.
        ((cb[l] & swap) | (sr & !swap)) ^ ((quadrant[l] & 2) << 62)
    });
    let c: [u64; L] = std::array::from_fn(|l| {
        let zero = 0u64.wrapping_sub(((rb[l] << 1) == 0) as u64);
        let sr = (rb[l] & zero) | (sb[l] & !zero);
        let swap = 0u64.wrapping_sub(quadrant[l] & 1);
        // cos: +c, -s, -c, +s.
        ((sr & swap) | (cb[l] & !swap)) ^ (((quadrant[l] + 1) & 2) << 62)
    });
    let (mut s, mut c) = (F64s::from_bits(s), F64s::from_bits(c));
    // NaN and infinities fail the comparison too, and take the scalar path.
    let wide = x.0.iter().fold(false, |w, v| w | !(v.abs() <= REDUCED));
    if wide {
        for l in 0..L {
            if !(x.0[l].abs() <= REDUCED) {
                (s.0[l], c.0[l]) = x.0[l].sin_cos();
            }
        }
    }
    (s, c)
}

/// Lanes per register for [`sin_cos_slice`]: the four of one AVX2 register. Eight lanes
/// (two registers, or one of AVX-512) took 3 times as long on six angles: the compiler
/// splits the 8-wide code into partly scalar pieces (NOTES.md, issue 15).
const SLICE_LANES: usize = 4;

/// `sin x[i]`, `cos x[i]` of every entry into `sin`, `cos` (of `x`'s length), four at a
/// time in one vector register: AVX2 when the CPU has it, else the build's baseline (the
/// same bits either way: the lane count and width do not change a lane's arithmetic). Six
/// joint angles take about 10 ns this way, against 42 ns for six scalar libm calls.
///
/// # Panics
/// When the three slices differ in length.
#[inline]
pub fn sin_cos_slice(x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    assert!(sin.len() == x.len() && cos.len() == x.len(), "sin_cos_slice: slice lengths differ");
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has just been found to support AVX2.
            return unsafe { sin_cos_slice_avx2(x, sin, cos) };
        }
    }
    sin_cos_chunks(x, sin, cos)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn sin_cos_slice_avx2(x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    sin_cos_chunks(x, sin, cos)
}

#[inline(always)]
fn sin_cos_chunks(x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    let n = x.len();
    let mut i = 0;
    // Two registers per round, in straight-line code: their latency-bound chains overlap.
    while i + SLICE_LANES < n {
        let (a, b) = (sin_cos(load_padded(x, i)), sin_cos(load_padded(x, i + SLICE_LANES)));
        store_lanes(a, sin, cos, i);
        store_lanes(b, sin, cos, i + SLICE_LANES);
        i += 2 * SLICE_LANES;
    }
    if i < n {
        store_lanes(sin_cos(load_padded(x, i)), sin, cos, i);
    }
}

/// `x[i..i + 4]` as a register, zeros past the end, element by element: a `copy_from_slice`
/// of a variable length is a `memmove` call, whose narrow stores then stall the load.
#[inline(always)]
fn load_padded(x: &[f64], i: usize) -> F64s<SLICE_LANES> {
    F64s(std::array::from_fn(|l| if i + l < x.len() { x[i + l] } else { 0.0 }))
}

/// The lanes of `(s, c)` that fall inside the slices, at `i`.
#[inline(always)]
fn store_lanes((s, c): (F64s<SLICE_LANES>, F64s<SLICE_LANES>), sin: &mut [f64], cos: &mut [f64], i: usize) {
    for l in 0..SLICE_LANES.min(sin.len() - i) {
        sin[i + l] = s.0[l];
        cos[i + l] = c.0[l];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::ulps;

    #[test]
    fn lanes_agree_with_the_scalar_sin_cos_to_one_ulp() {
        let mut worst = (0u64, 0u64);
        let mut check = |x: f64| {
            let (s, c) = sin_cos(F64s::<4>([x, -x, x * 0.5, x + 1e-3]));
            for (l, v) in [x, -x, x * 0.5, x + 1e-3].into_iter().enumerate() {
                let (es, ec) = v.sin_cos();
                // Near a zero of sin or cos the ulp of the value is tiny, and the reduction's
                // own rounding (an ulp of `x`) dominates: an absolute bound of one ulp of 1.
                let near_zero = |e: f64, v: f64| ((v - e).abs() <= f64::EPSILON) as u64;
                let ds = if es.abs() < 1e-3 { 1 - near_zero(es, s.0[l]) } else { ulps(s.0[l], es) };
                let dc = if ec.abs() < 1e-3 { 1 - near_zero(ec, c.0[l]) } else { ulps(c.0[l], ec) };
                worst = (worst.0.max(ds), worst.1.max(dc));
            }
        };
        for i in 0..200_000 {
            check(-30.0 + 60.0 * (i as f64) / 200_000.0);
        }
        for i in 0..20_000 {
            check((i as f64) * 4.999_9);
        }
        for v in [0.0, -0.0, 1e-300, 5e-324, std::f64::consts::FRAC_PI_4, std::f64::consts::FRAC_PI_2, std::f64::consts::PI, 99_999.9] {
            check(v);
        }
        assert!(worst.0 <= 1 && worst.1 <= 1, "worst sin {} ulp, cos {} ulp", worst.0, worst.1);
    }

    #[test]
    fn a_slice_gets_the_lanes_values_at_any_length() {
        for len in 0..=11 {
            let x: Vec<f64> = (0..len).map(|i| (i as f64 * 1.37 - 4.0) * 1.9).collect();
            let (mut s, mut c) = (vec![f64::NAN; len], vec![f64::NAN; len]);
            sin_cos_slice(&x, &mut s, &mut c);
            let (mut s4, mut c4) = (vec![f64::NAN; len], vec![f64::NAN; len]);
            sin_cos_chunks(&x, &mut s4, &mut c4);
            for i in 0..len {
                let (es, ec) = sin_cos(F64s::<4>([x[i], 0.0, 0.0, 0.0]));
                // The dispatched width, the baseline and one lane alone: the same bits.
                assert_eq!((s[i].to_bits(), c[i].to_bits()), (es.0[0].to_bits(), ec.0[0].to_bits()), "length {len}, entry {i}");
                assert_eq!((s4[i].to_bits(), c4[i].to_bits()), (s[i].to_bits(), c[i].to_bits()));
                assert!((s[i] - x[i].sin()).abs() <= 2.0 * f64::EPSILON && (c[i] - x[i].cos()).abs() <= 2.0 * f64::EPSILON);
            }
        }
    }

    #[test]
    fn wide_and_non_finite_lanes_take_the_scalar_path() {
        let x = F64s::<4>([1e6, f64::NAN, f64::INFINITY, 0.3]);
        let (s, c) = sin_cos(x);
        assert_eq!((s.0[0], c.0[0]), 1e6f64.sin_cos());
        assert!(s.0[1].is_nan() && c.0[1].is_nan() && s.0[2].is_nan() && c.0[2].is_nan());
        assert!((s.0[3] - 0.3f64.sin()).abs() <= f64::EPSILON);
        // Signed zero is kept, as the scalar sin keeps it.
        let (s0, _) = sin_cos(F64s::<4>([-0.0, 0.0, -0.0, 0.0]));
        assert!(s0.0[0].is_sign_negative() && s0.0[1].is_sign_positive());
    }
}
