//! The rest-to-rest Fourier series of the design (Swevers et al. 1997), per joint `j`:
//!
//! `q_j(t) = q0_j + sum_k a_jk sin(k wf t) / (k wf) + b_jk (1 - cos(k wf t)) / (k wf)`,
//!
//! periodic with `T = 2 pi / wf`, at `q0` for `t = 0` (and `T`). Rest there (`qd = qdd = 0`)
//! is two linear conditions per joint, `sum_k a_jk = 0` and `sum_k k b_jk = 0`, which the
//! free coefficients satisfy by construction: `a_j1` and `b_j1` are eliminated, so the
//! optimiser sees `2 (K - 1)` unconstrained numbers per joint and `q`, `qd`, `qdd` are linear
//! in them, sample by sample (`q = q0 + Bq x`, `qd = Bv x`, `qdd = Ba x`).

use crate::error::{Error, Result};
use crate::trajectory::Fourier;
use nalgebra::DMatrix;

/// The rest-to-rest series: fundamental, rest point, harmonics.
#[derive(Debug, Clone)]
pub struct RestSeries {
    pub wf: f64,
    pub q0: Vec<f64>,
    pub harmonics: usize,
}

/// The series' basis sampled at times `t`: row `s` of `q`, `v`, `a` maps one joint's free
/// coefficients to its position excursion, velocity and acceleration at `t[s]`.
#[derive(Debug, Clone)]
pub struct Basis {
    pub t: Vec<f64>,
    pub q: DMatrix<f64>,
    pub v: DMatrix<f64>,
    pub a: DMatrix<f64>,
}

impl RestSeries {
    pub fn new(period: f64, q0: Vec<f64>, harmonics: usize) -> Result<RestSeries> {
        if !(period > 0.0 && period.is_finite()) {
            return Err(Error::setting("period", format!("{period}: must be a positive duration in s")));
        }
        if !(2..=100).contains(&harmonics) {
            return Err(Error::setting(
                "harmonics",
                format!("{harmonics}: expected 2..=100 (a series that starts and ends at rest needs at least 2 harmonics)"),
            ));
        }
        Ok(RestSeries { wf: 2.0 * std::f64::consts::PI / period, q0, harmonics })
    }

    pub fn dof(&self) -> usize {
        self.q0.len()
    }
    pub fn period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.wf
    }
    /// Free coefficients per joint.
    pub fn per_joint(&self) -> usize {
        2 * (self.harmonics - 1)
    }
    pub fn n_free(&self) -> usize {
        self.per_joint() * self.dof()
    }

    /// The basis at `samples` evenly spaced times over one period (`t_s = s T / samples`).
    pub fn basis(&self, samples: usize) -> Basis {
        let t: Vec<f64> = (0..samples).map(|s| self.period() * s as f64 / samples as f64).collect();
        self.basis_at(&t)
    }

    pub fn basis_at(&self, t: &[f64]) -> Basis {
        let m = self.per_joint();
        let k1 = self.harmonics - 1;
        let (mut bq, mut bv, mut ba) = (DMatrix::zeros(t.len(), m), DMatrix::zeros(t.len(), m), DMatrix::zeros(t.len(), m));
        let w = self.wf;
        for (s, &ts) in t.iter().enumerate() {
            let (s1, c1) = (w * ts).sin_cos();
            for i in 0..k1 {
                let k = (i + 2) as f64;
                let (sk, ck) = (k * w * ts).sin_cos();
                // a_k, with a_1 = -sum a_k.
                bq[(s, i)] = sk / (k * w) - s1 / w;
                bv[(s, i)] = ck - c1;
                ba[(s, i)] = -k * w * sk + w * s1;
                // b_k, with b_1 = -sum k b_k.
                let c = k1 + i;
                bq[(s, c)] = (1.0 - ck) / (k * w) - k * (1.0 - c1) / w;
                bv[(s, c)] = sk - k * s1;
                ba[(s, c)] = k * w * ck - k * w * c1;
            }
        }
        Basis { t: t.to_vec(), q: bq, v: bv, a: ba }
    }

    /// All `K` coefficients `(a_j, b_j)` of joint `j` from its free ones.
    pub fn coefficients(&self, x_j: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let k1 = self.harmonics - 1;
        let (fa, fb) = x_j.split_at(k1);
        let mut a = vec![-fa.iter().sum::<f64>()];
        a.extend_from_slice(fa);
        let mut b = vec![-fb.iter().enumerate().map(|(i, v)| (i + 2) as f64 * v).sum::<f64>()];
        b.extend_from_slice(fb);
        (a, b)
    }

    /// `(a, b)`, one row of `K` coefficients per joint, from the free coefficients `x`
    /// (joint after joint).
    pub fn all_coefficients(&self, x: &[f64]) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let m = self.per_joint();
        (0..self.dof()).map(|j| self.coefficients(&x[j * m..(j + 1) * m])).unzip()
    }

    /// The analytic trajectory for free coefficients `x`.
    pub fn trajectory(&self, x: &[f64]) -> Fourier {
        let (a, b) = self.all_coefficients(x);
        Fourier::at_rest(self.wf, &self.q0, a, b).expect("one row per joint")
    }
}
