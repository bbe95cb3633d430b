//! Joint friction `Fv qd + Fc c(qd) + OFF` with the Coulomb term `c` chosen per call site.

use crate::simd::{self, F64s};

/// Form of the Coulomb term `c(qd)` multiplying `Fc`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Coulomb {
    /// `sign(qd)`, with `sign(0) = 0` (as MATLAB's `sign`).
    Sign,
    /// `(2/pi) atan(alpha qd)`, the continuous form used in the controller (paper
    /// section IV, below eq. 16).
    Smooth { alpha: f64 },
}

impl Coulomb {
    #[inline]
    pub fn eval(self, qd: f64) -> f64 {
        match self {
            Coulomb::Sign => {
                if qd > 0.0 {
                    1.0
                } else if qd < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            // Through the one compiled lane `atan`, so that a joint's term has the same bits
            // here, in `eval_into` and in `eval_lanes`.
            Coulomb::Smooth { alpha } => {
                let mut out = [0.0];
                simd::atan_slice(alpha, &[qd], &mut out);
                std::f64::consts::FRAC_2_PI * out[0]
            }
        }
    }

    /// [`eval`](Self::eval) of every entry of `qd` into `out` (the same bits), the `atan`s
    /// four lanes at a time ([`simd::atan_slice`]): libm's took 12 ns each for the large
    /// arguments of `alpha = 1000`.
    #[inline]
    pub fn eval_into(self, qd: &[f64], out: &mut [f64]) {
        match self {
            Coulomb::Sign => {
                for (o, v) in out.iter_mut().zip(qd) {
                    *o = self.eval(*v);
                }
            }
            Coulomb::Smooth { alpha } => {
                simd::atan_slice(alpha, qd, out);
                for o in out.iter_mut() {
                    *o *= std::f64::consts::FRAC_2_PI;
                }
            }
        }
    }

    /// [`eval`](Self::eval) of every lane (the same bits).
    #[inline(always)]
    pub fn eval_lanes<const L: usize>(self, qd: F64s<L>) -> F64s<L> {
        let mut out = F64s::splat(0.0);
        self.eval_into(&qd.0, &mut out.0);
        out
    }

    /// `d/dqd` of [`eval`](Self::eval): 0 for `sign` (away from 0), `(2/pi) alpha / (1 + (alpha qd)^2)`.
    #[inline]
    pub fn slope(self, qd: f64) -> f64 {
        match self {
            Coulomb::Sign => 0.0,
            Coulomb::Smooth { alpha } => std::f64::consts::FRAC_2_PI * alpha / (1.0 + (alpha * qd).powi(2)),
        }
    }
}
