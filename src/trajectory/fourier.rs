//! Finite Fourier series per joint (Swevers' periodic exciting trajectories):
//! `q_j(t) = q0_j + sum_k a_jk / (k wf) sin(k wf t) - b_jk / (k wf) cos(k wf t)`,
//! scaled so as to stay inside position, velocity and acceleration limits.

use super::Trajectory;
use crate::error::{Error, Result};
use crate::model::Model;

#[derive(Debug, Clone)]
pub struct Fourier {
    /// Fundamental pulsation `wf` [rad/s].
    wf: f64,
    q0: Vec<f64>,
    /// `a[j][k]`, `b[j][k]` for harmonics `k + 1`.
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    /// Per joint and harmonic, the products [`eval`](Trajectory::eval) needs, computed when
    /// the coefficients are set: `a/w`, `b/w`, `-a w`, `b w` (the same values as computing
    /// them at every call; they were its divisions, a third of its cost).
    terms: Vec<Vec<[f64; 4]>>,
}

impl Fourier {
    pub fn new(wf: f64, q0: Vec<f64>, a: Vec<Vec<f64>>, b: Vec<Vec<f64>>) -> Result<Fourier> {
        if !(wf > 0.0 && wf.is_finite()) {
            return Err(Error::setting("trajectory.wf", "the fundamental pulsation must be positive"));
        }
        if a.len() != q0.len() || b.len() != q0.len() || a.iter().zip(&b).any(|(x, y)| x.len() != y.len()) {
            return Err(Error::setting("trajectory", "q0, a and b must have one row per joint and equal harmonics"));
        }
        let mut f = Fourier { wf, q0, a, b, terms: Vec::new() };
        f.refresh_terms();
        Ok(f)
    }

    /// The fundamental pulsation `wf` [rad/s].
    pub fn wf(&self) -> f64 {
        self.wf
    }
    /// The offsets `q0`, one per joint.
    pub fn q0(&self) -> &[f64] {
        &self.q0
    }
    /// `a[j][k]` and `b[j][k]` for harmonics `k + 1`.
    pub fn coefficients(&self) -> (&[Vec<f64>], &[Vec<f64>]) {
        (&self.a, &self.b)
    }

    fn refresh_terms(&mut self) {
        let wf = self.wf;
        self.terms = self
            .a
            .iter()
            .zip(&self.b)
            .map(|(aj, bj)| {
                aj.iter()
                    .zip(bj)
                    .enumerate()
                    .map(|(k, (a, b))| {
                        let w = wf * (k + 1) as f64;
                        [a / w, b / w, -a * w, b * w]
                    })
                    .collect()
            })
            .collect();
    }

    /// The series `q_j(t) = q_rest_j + sum_k a_jk sin(k wf t) / (k wf) + b_jk (1 - cos(k wf t)) / (k wf)`
    /// (the form of `idim excite`): at `q_rest` for `t = 0`, and at rest there when
    /// `sum_k a_jk = 0` and `sum_k k b_jk = 0`.
    pub fn at_rest(wf: f64, q_rest: &[f64], a: Vec<Vec<f64>>, b: Vec<Vec<f64>>) -> Result<Fourier> {
        let offset = q_rest
            .iter()
            .zip(&b)
            .map(|(q, bj)| q + bj.iter().enumerate().map(|(k, v)| v / (wf * (k + 1) as f64)).sum::<f64>())
            .collect();
        Fourier::new(wf, offset, a, b)
    }

    /// Deterministic pseudo-random coefficients for `harmonics` harmonics, centred in the
    /// model's position limits and scaled to use `fraction` of every limit.
    pub fn exciting(model: &Model, wf: f64, harmonics: usize, seed: u64, fraction: f64) -> Result<Fourier> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let n = model.dof();
        let mut q0 = Vec::with_capacity(n);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for j in model.joints() {
            let l = j.limits;
            q0.push(if l.q_min.is_finite() && l.q_max.is_finite() { 0.5 * (l.q_min + l.q_max) } else { 0.0 });
            a.push((0..harmonics).map(|_| rng.random_range(-1.0..1.0)).collect());
            b.push((0..harmonics).map(|_| rng.random_range(-1.0..1.0)).collect());
        }
        let mut f = Fourier::new(wf, q0, a, b)?;
        f.fit_to_limits(model, fraction)?;
        Ok(f)
    }

    /// Scale each joint's harmonics so that its position excursion, velocity and acceleration
    /// peaks use at most `fraction` of the model's limits (infinite limits are ignored).
    pub fn fit_to_limits(&mut self, model: &Model, fraction: f64) -> Result<()> {
        let period = 2.0 * std::f64::consts::PI / self.wf;
        let samples = 2000;
        for (j, joint) in model.joints().iter().enumerate() {
            let l = joint.limits;
            let (mut dq, mut vmax, mut amax) = (0.0f64, 0.0f64, 0.0f64);
            for s in 0..samples {
                let t = period * s as f64 / samples as f64;
                let (q, v, a) = self.joint(j, t);
                dq = dq.max((q - self.q0[j]).abs());
                vmax = vmax.max(v.abs());
                amax = amax.max(a.abs());
            }
            let half_range = 0.5 * (l.q_max - l.q_min);
            let mut scale = f64::INFINITY;
            for (peak, lim) in [(dq, half_range), (vmax, l.qd_max), (amax, l.qdd_max)] {
                if lim.is_finite() && peak > 0.0 {
                    scale = scale.min(fraction * lim / peak);
                }
            }
            if scale.is_finite() {
                self.a[j].iter_mut().chain(self.b[j].iter_mut()).for_each(|c| *c *= scale);
                self.refresh_terms();
            }
        }
        Ok(())
    }

    fn joint(&self, j: usize, t: f64) -> (f64, f64, f64) {
        self.joint_at(j, (self.wf * t).sin_cos())
    }

    /// Joint `j` given `sin, cos` of `wf t`. Harmonics by angle addition from the fundamental:
    /// one `sin_cos` per instant instead of one per harmonic (the rounding grows with the
    /// harmonic number, about 1e-15 here).
    #[inline]
    fn joint_at(&self, j: usize, (s1, c1): (f64, f64)) -> (f64, f64, f64) {
        let (mut q, mut v, mut acc) = (self.q0[j], 0.0, 0.0);
        let (mut s, mut c) = (s1, c1);
        for (k, ((a, b), [a_w, b_w, ma_w, bw])) in self.a[j].iter().zip(&self.b[j]).zip(&self.terms[j]).enumerate() {
            if k > 0 {
                (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
            }
            q += a_w * s - b_w * c;
            v += a * c + b * s;
            acc += ma_w * s + bw * c;
        }
        (q, v, acc)
    }
}

/// Harmonics whose sines and cosines [`Fourier::eval`] computes once for all joints (on the
/// stack); a longer series takes them joint by joint.
const SHARED_HARMONICS: usize = 32;

impl Trajectory for Fourier {
    fn dof(&self) -> usize {
        self.q0.len()
    }
    fn eval(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        // Every joint shares the fundamental, and so the harmonics: they are computed once
        // (the same operations as `joint_at`'s angle additions, so the same bits) when they fit
        // on the stack.
        let sc = (self.wf * t).sin_cos();
        let harmonics = self.a.first().map_or(0, Vec::len);
        if harmonics > SHARED_HARMONICS || self.a.iter().any(|a| a.len() != harmonics) {
            for j in 0..self.q0.len() {
                (q[j], qd[j], qdd[j]) = self.joint_at(j, sc);
            }
            return;
        }
        let mut sin_cos = [(0.0, 0.0); SHARED_HARMONICS];
        let (s1, c1) = sc;
        let (mut s, mut c) = sc;
        for (k, h) in sin_cos.iter_mut().take(harmonics).enumerate() {
            if k > 0 {
                (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
            }
            *h = (s, c);
        }
        for j in 0..self.q0.len() {
            let (mut qj, mut v, mut acc) = (self.q0[j], 0.0, 0.0);
            for (((a, b), [a_w, b_w, ma_w, bw]), (s, c)) in self.a[j].iter().zip(&self.b[j]).zip(&self.terms[j]).zip(&sin_cos) {
                qj += a_w * s - b_w * c;
                v += a * c + b * s;
                acc += ma_w * s + bw * c;
            }
            (q[j], qd[j], qdd[j]) = (qj, v, acc);
        }
    }
    fn period(&self) -> Option<f64> {
        Some(2.0 * std::f64::consts::PI / self.wf)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `eval`'s shared harmonics give each joint the bits of its own series (`joint`), for
    /// short series (shared) and long ones (joint by joint).
    #[test]
    fn shared_harmonics_have_each_joints_bits() {
        for harmonics in [1, 5, SHARED_HARMONICS, SHARED_HARMONICS + 3] {
            let coef = |j: usize, k: usize, phase: f64| ((j * 7 + k * 3) as f64 * 0.71 + phase).sin();
            let a = (0..3).map(|j| (0..harmonics).map(|k| coef(j, k, 0.0)).collect()).collect();
            let b = (0..3).map(|j| (0..harmonics).map(|k| coef(j, k, 1.3)).collect()).collect();
            let f = Fourier::new(0.628, vec![0.1, -0.2, 0.3], a, b).unwrap();
            let (mut q, mut qd, mut qdd) = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]);
            for t in [0.0, 1e-3, 0.4567, 3.0, 17.25] {
                f.eval(t, &mut q, &mut qd, &mut qdd);
                for j in 0..3 {
                    let (eq, ev, ea) = f.joint(j, t);
                    assert_eq!([q[j], qd[j], qdd[j]].map(f64::to_bits), [eq, ev, ea].map(f64::to_bits), "{harmonics} harmonics, joint {j}, t = {t}");
                }
            }
        }
    }
}
