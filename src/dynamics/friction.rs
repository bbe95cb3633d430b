//! Joint friction `Fv qd + Fc c(qd) + OFF` with the Coulomb term `c` chosen per call site.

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
            Coulomb::Smooth { alpha } => std::f64::consts::FRAC_2_PI * (alpha * qd).atan(),
        }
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
