//! The entropic (log-det) divergence of a body's pseudo-inertia from its prior ([LW]), and its one-dimensional counterpart for the drive terms.
//!
//! A body's pseudo-inertia `J = [[tr(I)/2 1 - I, MS], [MS', M]]` is linear in its ten
//! standard parameters ([WKS]); the body is physical exactly when `J >= 0`. The Bregman
//! divergence of `-log det` from a prior `J0 > 0`,
//! `D(J || J0) = tr(J0^-1 J) - log det(J0^-1 J) - 4`,
//! is zero at the prior, convex, invariant to the choice of frame and of units (it depends on
//! `J0^-1 J` only), and grows without bound as `J` approaches the edge of the physical set:
//! as a regulariser it keeps bodies away from rods and point masses, where a Euclidean pull
//! would not, and its weight needs no units. For a scalar that must stay positive (rotor
//! inertia, friction) the same construction gives `x / x0 - log(x / x0) - 1`.

use nalgebra::Matrix4;

/// `dJ / dp_k` for the parameters in Khalil's order `[XX XY XZ YY YZ ZZ MX MY MZ M]`.
pub fn basis() -> [Matrix4<f64>; 10] {
    let mut e = [Matrix4::zeros(); 10];
    // tr(I)/2 puts one half of XX, YY, ZZ on each of the first three diagonal entries; `-I`
    // takes the whole of it from its own.
    for (k, own) in [(0usize, 0usize), (3, 1), (5, 2)] {
        for a in 0..3 {
            e[k][(a, a)] = if a == own { -0.5 } else { 0.5 };
        }
    }
    for (k, a, b) in [(1usize, 0usize, 1usize), (2, 0, 2), (4, 1, 2)] {
        e[k][(a, b)] = -1.0;
        e[k][(b, a)] = -1.0;
    }
    for (k, a) in [(6usize, 0usize), (7, 1), (8, 2)] {
        e[k][(a, 3)] = 1.0;
        e[k][(3, a)] = 1.0;
    }
    e[9][(3, 3)] = 1.0;
    e
}

/// `J(p) = sum_k p_k E_k`.
pub fn pseudo_inertia(basis: &[Matrix4<f64>; 10], p: &[f64; 10]) -> Matrix4<f64> {
    let mut j = Matrix4::zeros();
    for k in 0..10 {
        j += basis[k] * p[k];
    }
    j
}

/// A prior pseudo-inertia, positive definite, ready for the divergence.
#[derive(Debug, Clone)]
pub struct BodyPrior {
    inv: Matrix4<f64>,
    log_det: f64,
}

impl BodyPrior {
    /// `None` unless `j0` is positive definite.
    pub fn new(j0: &Matrix4<f64>) -> Option<BodyPrior> {
        let ch = j0.cholesky()?;
        let log_det = 2.0 * (0..4).map(|i| ch.l_dirty()[(i, i)].ln()).sum::<f64>();
        Some(BodyPrior { inv: ch.inverse(), log_det })
    }

    /// `D(J || J0)`; `None` when `J` is not positive definite.
    pub fn value(&self, j: &Matrix4<f64>) -> Option<f64> {
        let ch = j.cholesky()?;
        let log_det = 2.0 * (0..4).map(|i| ch.l_dirty()[(i, i)].ln()).sum::<f64>();
        Some((self.inv.component_mul(j)).sum() - log_det + self.log_det - 4.0)
    }

    /// The divergence with its gradient and Hessian in the ten parameters:
    /// `g_k = tr((J0^-1 - J^-1) E_k)`, `H_kl = tr(J^-1 E_k J^-1 E_l)`.
    pub fn derivatives(&self, basis: &[Matrix4<f64>; 10], j: &Matrix4<f64>, g: &mut [f64; 10], h: &mut [[f64; 10]; 10]) -> Option<f64> {
        let ch = j.cholesky()?;
        let log_det = 2.0 * (0..4).map(|i| ch.l_dirty()[(i, i)].ln()).sum::<f64>();
        let jinv = ch.inverse();
        let d = self.inv - jinv;
        let mut b = [Matrix4::zeros(); 10];
        for k in 0..10 {
            g[k] = d.component_mul(&basis[k]).sum();
            b[k] = jinv * basis[k] * jinv;
        }
        for k in 0..10 {
            for l in k..10 {
                let v = b[k].component_mul(&basis[l]).sum();
                h[k][l] = v;
                h[l][k] = v;
            }
        }
        Some(self.inv.component_mul(j).sum() - log_det + self.log_det - 4.0)
    }
}

/// `x / x0 - log(x / x0) - 1` with its first and second derivatives; `None` for `x <= 0`.
pub fn scalar(x: f64, x0: f64) -> Option<(f64, f64, f64)> {
    (x > 0.0).then(|| (x / x0 - (x / x0).ln() - 1.0, 1.0 / x0 - 1.0 / x, 1.0 / (x * x)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::BodyInertia;
    use nalgebra::{Matrix3, Vector3};

    fn body(m: f64, c: [f64; 3], d: [f64; 3]) -> [f64; 10] {
        BodyInertia::from_centre_of_mass(m, Vector3::from(c), Matrix3::from_diagonal(&Vector3::from(d))).to_khalil()
    }

    #[test]
    fn the_basis_gives_the_pseudo_inertia_of_spatial() {
        let p = body(2.0, [0.1, -0.2, 0.3], [0.02, 0.03, 0.04]);
        let j = pseudo_inertia(&basis(), &p);
        assert!((j - BodyInertia::from_khalil(&p).pseudo_inertia()).norm() < 1e-15);
    }

    #[test]
    fn the_divergence_is_zero_at_the_prior_and_its_derivatives_match_differences() {
        let e = basis();
        let p0 = body(2.0, [0.1, -0.2, 0.3], [0.02, 0.03, 0.04]);
        let prior = BodyPrior::new(&pseudo_inertia(&e, &p0)).unwrap();
        assert!(prior.value(&pseudo_inertia(&e, &p0)).unwrap().abs() < 1e-12);
        let p = body(2.5, [0.05, -0.1, 0.2], [0.03, 0.02, 0.045]);
        let (mut g, mut h) = ([0.0; 10], [[0.0; 10]; 10]);
        let f = prior.derivatives(&e, &pseudo_inertia(&e, &p), &mut g, &mut h).unwrap();
        assert!(f > 0.0);
        for k in 0..10 {
            let step = 1e-6 * (1.0 + p[k].abs());
            let (mut a, mut b) = (p, p);
            a[k] += step;
            b[k] -= step;
            let (fa, fb) = (prior.value(&pseudo_inertia(&e, &a)).unwrap(), prior.value(&pseudo_inertia(&e, &b)).unwrap());
            assert!(((fa - fb) / (2.0 * step) - g[k]).abs() < 1e-5 * (1.0 + g[k].abs()), "gradient {k}");
            let (mut ga, mut gb, mut hh) = ([0.0; 10], [0.0; 10], [[0.0; 10]; 10]);
            prior.derivatives(&e, &pseudo_inertia(&e, &a), &mut ga, &mut hh).unwrap();
            prior.derivatives(&e, &pseudo_inertia(&e, &b), &mut gb, &mut hh).unwrap();
            for l in 0..10 {
                let fd = (ga[l] - gb[l]) / (2.0 * step);
                assert!((fd - h[l][k]).abs() < 1e-4 * (1.0 + h[l][k].abs()), "hessian {l} {k}: {fd} vs {}", h[l][k]);
            }
        }
        // Outside the physical set there is no value.
        let bad = body(1.0, [0.0; 3], [0.01, 0.01, 0.05]);
        assert!(prior.value(&pseudo_inertia(&e, &bad)).is_none());
    }

    #[test]
    fn the_divergence_does_not_depend_on_units() {
        // The same two bodies in millimetres and grams: the same divergence.
        let e = basis();
        let p0 = body(2.0, [0.1, -0.2, 0.3], [0.02, 0.03, 0.04]);
        let p = body(2.5, [0.05, -0.1, 0.2], [0.03, 0.02, 0.045]);
        let scale = |p: &[f64; 10]| {
            let mut q = *p;
            for k in 0..6 {
                q[k] *= 1e3 * 1e6;
            }
            for k in 6..9 {
                q[k] *= 1e3 * 1e3;
            }
            q[9] *= 1e3;
            q
        };
        let d = BodyPrior::new(&pseudo_inertia(&e, &p0)).unwrap().value(&pseudo_inertia(&e, &p)).unwrap();
        let ds = BodyPrior::new(&pseudo_inertia(&e, &scale(&p0))).unwrap().value(&pseudo_inertia(&e, &scale(&p))).unwrap();
        assert!((d - ds).abs() < 1e-9 * d, "{d} vs {ds}");
    }
}
