//! Excitation criteria of the base regressor `W` stacked over the samples (paper section
//! III: the trajectory must excite every base parameter), with their gradients `df/dW`.
//!
//! - `cond`: the condition number of `W D^-1`, `D = diag(|w_c|)`: every column scaled to unit
//!   norm. Unscaled, `cond(W)` mixes units (N m per kg m^2 against N m per N m s/rad) and
//!   changes with them; equilibrated, it is unit-free and within `sqrt(b)` of the best
//!   diagonal scaling (van der Sluis 1969), so the optimum no longer favours the columns that
//!   happen to be large in SI units. The optimiser minimises `ln(l_max / l_min)` of
//!   `A = D^-1 W'W D^-1` (`2 ln cond`).
//! - `logdet`: D-optimality, maximise `ln det(W'W)` (the information matrix up to the noise
//!   variance). A fixed column scaling only shifts it by a constant, so it needs none; it
//!   minimises the volume of the confidence ellipsoid, hence the predicted `%sigma`.
//!
//! - `birdy`: BIRDy's criterion (Leboutet et al. 2021), `cond(W'W) + k / sigma_min(W)` with
//!   `k = 100`, on the regressor in SI units as BIRDy uses it: the condition number squared,
//!   plus a term that rewards amplitude (the smallest singular value in N m per unit).
//!
//! `cond` and `logdet` are computed through `A`'s symmetric eigen-decomposition (`ln det W'W = ln det A +
//! sum ln C_cc`), which keeps the rounding of columns that differ by many decades out of it.

use nalgebra::{DMatrix, SymmetricEigen};

/// Eigenvalues of the equilibrated information matrix below this are rank deficiency.
const EIGEN_FLOOR: f64 = 1e-12;

/// The criterion an exciting trajectory optimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Criterion {
    /// Condition number of the column-equilibrated base regressor.
    #[default]
    Cond,
    /// D-optimality: `ln det` of the information matrix.
    Logdet,
    /// BIRDy's `cond(W'W) + 100 / sigma_min(W)` (unscaled).
    Birdy,
}

/// The weight `k` of BIRDy's `1 / sigma_min(W)` term.
pub const BIRDY_WEIGHT: f64 = 100.0;

impl Criterion {
    pub fn parse(s: &str) -> Option<Criterion> {
        match s {
            "cond" => Some(Criterion::Cond),
            "logdet" => Some(Criterion::Logdet),
            "birdy" => Some(Criterion::Birdy),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Criterion::Cond => "cond",
            Criterion::Logdet => "logdet",
            Criterion::Birdy => "birdy",
        }
    }
}

/// The figures of one stacked regressor.
#[derive(Debug, Clone)]
pub struct Information {
    /// `W'W`.
    pub c: DMatrix<f64>,
    /// Column norms `|w_c|`.
    pub d: Vec<f64>,
    /// `D^-1 W'W D^-1` and its eigen-decomposition.
    pub eig: SymmetricEigen<f64, nalgebra::Dyn>,
    /// `W'W`'s own eigen-decomposition (BIRDy's criterion), when first asked for.
    unscaled: std::cell::OnceCell<SymmetricEigen<f64, nalgebra::Dyn>>,
}

impl Information {
    /// From the stacked regressor `W` (rows: samples x joints).
    pub fn of(w: &DMatrix<f64>) -> Information {
        // `transpose() *` goes through matrixmultiply's blocked kernel; `tr_mul` takes one
        // dot product per entry (5x slower at 1500 x 58).
        Information::from_gram(w.transpose() * w)
    }

    pub fn from_gram(c: DMatrix<f64>) -> Information {
        let p = c.ncols();
        let d: Vec<f64> = (0..p).map(|i| c[(i, i)].max(0.0).sqrt()).collect();
        let a = DMatrix::from_fn(p, p, |i, j| if d[i] > 0.0 && d[j] > 0.0 { c[(i, j)] / (d[i] * d[j]) } else { 0.0 });
        Information { c, d, eig: SymmetricEigen::new(a), unscaled: std::cell::OnceCell::new() }
    }

    fn unscaled_eig(&self) -> &SymmetricEigen<f64, nalgebra::Dyn> {
        self.unscaled.get_or_init(|| SymmetricEigen::new(self.c.clone()))
    }

    /// The extreme eigenvalues of `W'W` and their indices (`(lo, hi)`).
    fn unscaled_extremes(&self) -> (usize, usize) {
        let ev = &self.unscaled_eig().eigenvalues;
        let lo = (0..ev.len()).min_by(|&a, &b| ev[a].total_cmp(&ev[b])).unwrap_or(0);
        let hi = (0..ev.len()).max_by(|&a, &b| ev[a].total_cmp(&ev[b])).unwrap_or(0);
        (lo, hi)
    }

    /// BIRDy's criterion `cond(W'W) + k / sigma_min(W)` (infinite when rank-deficient).
    pub fn birdy(&self) -> f64 {
        let (lo, hi) = self.unscaled_extremes();
        let ev = &self.unscaled_eig().eigenvalues;
        if ev[lo] > 0.0 {
            ev[hi] / ev[lo] + BIRDY_WEIGHT / ev[lo].sqrt()
        } else {
            f64::INFINITY
        }
    }

    fn extremes(&self) -> (usize, usize) {
        let ev = &self.eig.eigenvalues;
        let (mut lo, mut hi) = (0, 0);
        for i in 0..ev.len() {
            if ev[i] < ev[lo] {
                lo = i;
            }
            if ev[i] > ev[hi] {
                hi = i;
            }
        }
        (lo, hi)
    }

    /// Condition number of the column-equilibrated regressor (infinite when rank-deficient).
    pub fn cond(&self) -> f64 {
        let (lo, hi) = self.extremes();
        let (l, h) = (self.eig.eigenvalues[lo], self.eig.eigenvalues[hi]);
        if l > 0.0 {
            (h / l).sqrt()
        } else {
            f64::INFINITY
        }
    }

    /// Condition number of the regressor as it is, in SI units.
    pub fn cond_unscaled(&self) -> f64 {
        let e = &self.unscaled_eig().eigenvalues;
        let (l, h) = (e.min(), e.max());
        if l > 0.0 {
            (h / l).sqrt()
        } else {
            f64::INFINITY
        }
    }

    /// `ln det W'W` (`-inf` when rank-deficient).
    pub fn logdet(&self) -> f64 {
        let ev = &self.eig.eigenvalues;
        if ev.iter().any(|l| *l <= 0.0) || self.d.iter().any(|d| *d <= 0.0) {
            return f64::NEG_INFINITY;
        }
        ev.iter().map(|l| l.ln()).sum::<f64>() + self.d.iter().map(|d| 2.0 * d.ln()).sum::<f64>()
    }

    /// `(W'W)^-1` (the covariance of the LS estimate over the noise variance).
    pub fn covariance(&self) -> Option<DMatrix<f64>> {
        let p = self.d.len();
        if self.eig.eigenvalues.iter().any(|l| *l <= 0.0) || self.d.iter().any(|d| *d <= 0.0) {
            return None;
        }
        let v = &self.eig.eigenvectors;
        let inv_a = v * DMatrix::from_diagonal(&self.eig.eigenvalues.map(|l| 1.0 / l)) * v.transpose();
        Some(DMatrix::from_fn(p, p, |i, j| inv_a[(i, j)] / (self.d[i] * self.d[j])))
    }

    /// The value the optimiser minimises: `ln(l_max / l_min)` for `cond`, `-ln det W'W` for
    /// `logdet`. Large (not NaN) when rank-deficient.
    ///
    /// With `softness = p > 0`, `cond`'s extreme eigenvalues are replaced by power means,
    /// `(1/p) ln sum l_i^p + (1/p) ln sum l_i^-p`, which tends to `ln(l_max / l_min)` from
    /// above as `p` grows: the min-max of the condition number is not differentiable where
    /// eigenvalues cross (at the optimum many of them cluster at the bottom), and gradient
    /// methods stall on it; the optimiser follows `p = 4, 16, 64`.
    pub fn objective(&self, criterion: Criterion, softness: f64) -> f64 {
        // `A` has unit diagonal, so `l_max >= 1`: eigenvalues below 1e-12 are rank
        // deficiency, floored so that the optimiser's trial points get a large finite value.
        let floor = EIGEN_FLOOR;
        match criterion {
            Criterion::Cond if softness > 0.0 => {
                let (lo, hi) = self.extremes();
                let ev = &self.eig.eigenvalues;
                let (l, h) = (ev[lo].max(floor), ev[hi].max(floor));
                let p = softness;
                let up: f64 = ev.iter().map(|v| (v.max(floor) / h).powf(p)).sum();
                let down: f64 = ev.iter().map(|v| (l / v.max(floor)).powf(p)).sum();
                h.ln() + up.ln() / p - l.ln() + down.ln() / p
            }
            Criterion::Cond => {
                let (lo, hi) = self.extremes();
                self.eig.eigenvalues[hi].max(floor).ln() - self.eig.eigenvalues[lo].max(floor).ln()
            }
            Criterion::Logdet => {
                let ev = &self.eig.eigenvalues;
                -(ev.iter().map(|l| l.max(floor).ln()).sum::<f64>() + self.d.iter().map(|d| 2.0 * d.max(1e-150).ln()).sum::<f64>())
            }
            Criterion::Birdy => {
                let (l, h, _, _) = self.birdy_extremes();
                h / l + BIRDY_WEIGHT / l.sqrt()
            }
        }
    }

    /// `W'W`'s smallest eigenvalue floored at `EIGEN_FLOOR` times the largest (the
    /// optimiser's trial points get a large finite value), the largest, and their indices.
    fn birdy_extremes(&self) -> (f64, f64, usize, usize) {
        let (lo, hi) = self.unscaled_extremes();
        let ev = &self.unscaled_eig().eigenvalues;
        (ev[lo].max(EIGEN_FLOOR * ev[hi].abs().max(f64::MIN_POSITIVE)), ev[hi], lo, hi)
    }

    /// [`gram_gradient`](Self::gram_gradient) of BIRDy's criterion.
    fn birdy_gradient(&self) -> DMatrix<f64> {
        // d(h / l) = dh / l - h dl / l^2, d(k l^-1/2) = -(k/2) l^-3/2 dl, and
        // dl = v' dC v for the eigenpair (l, v) of C.
        let (l, h, lo, hi) = self.birdy_extremes();
        let e = self.unscaled_eig();
        let (vh, vl) = (e.eigenvectors.column(hi), e.eigenvectors.column(lo));
        let wl = h / (l * l) + 0.5 * BIRDY_WEIGHT / (l * l.sqrt());
        vh * vh.transpose() / l - vl * vl.transpose() * wl
    }

    /// `G` such that `d objective = sum_ab G_ab d(W'W)_ab` (symmetric), so that
    /// `d objective / dW = 2 W G`.
    pub fn gram_gradient(&self, criterion: Criterion, softness: f64) -> DMatrix<f64> {
        let p = self.d.len();
        let v = &self.eig.eigenvectors;
        let ev = &self.eig.eigenvalues;
        let floor = EIGEN_FLOOR;
        // F = d objective / dA.
        let f = match criterion {
            Criterion::Cond if softness > 0.0 => {
                let (lo, hi) = self.extremes();
                let (l, h) = (ev[lo].max(floor), ev[hi].max(floor));
                let p = softness;
                let up: f64 = ev.iter().map(|v| (v.max(floor) / h).powf(p)).sum();
                let down: f64 = ev.iter().map(|v| (l / v.max(floor)).powf(p)).sum();
                let weights = ev.map(|v| {
                    let v = v.max(floor);
                    ((v / h).powf(p) / up - (l / v).powf(p) / down) / v
                });
                v * DMatrix::from_diagonal(&weights) * v.transpose()
            }
            Criterion::Cond => {
                let (lo, hi) = self.extremes();
                let (vh, vl) = (v.column(hi), v.column(lo));
                vh * vh.transpose() / ev[hi].max(floor) - vl * vl.transpose() / ev[lo].max(floor)
            }
            Criterion::Logdet => -(v * DMatrix::from_diagonal(&ev.map(|l| 1.0 / l.max(floor))) * v.transpose()),
            Criterion::Birdy => return self.birdy_gradient(),
        };
        // A_ab = C_ab / (d_a d_b), d_a = sqrt(C_aa): the diagonal of C enters the scaling.
        let a = &self.eig.recompose();
        let fa = &f * a;
        // A column that is zero everywhere carries no information and gets no gradient.
        let inv = |i: usize| if self.d[i] > 0.0 { 1.0 / self.d[i] } else { 0.0 };
        let mut g = DMatrix::from_fn(p, p, |i, j| f[(i, j)] * inv(i) * inv(j));
        for i in 0..p {
            g[(i, i)] -= fa[(i, i)] * inv(i) * inv(i);
        }
        if criterion == Criterion::Logdet {
            // ln det C = ln det A + sum ln C_aa.
            for i in 0..p {
                g[(i, i)] -= inv(i) * inv(i);
            }
        }
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w() -> DMatrix<f64> {
        DMatrix::from_fn(12, 3, |i, j| ((i * 7 + j * 3) as f64 * 0.37).sin() * [1.0, 30.0, 0.02][j] + if j == 2 { 0.01 } else { 0.0 })
    }

    #[test]
    fn gradient_matches_differences() {
        for (crit, soft) in [(Criterion::Cond, 0.0), (Criterion::Cond, 8.0), (Criterion::Logdet, 0.0), (Criterion::Birdy, 0.0)] {
            let w0 = w();
            let info = Information::of(&w0);
            let g = 2.0 * &w0 * info.gram_gradient(crit, soft);
            for (r, c) in [(0, 0), (3, 1), (7, 2), (11, 1)] {
                let h = 1e-6 * w0[(r, c)].abs().max(1e-3);
                let (mut wp, mut wm) = (w0.clone(), w0.clone());
                wp[(r, c)] += h;
                wm[(r, c)] -= h;
                let fd = (Information::of(&wp).objective(crit, soft) - Information::of(&wm).objective(crit, soft)) / (2.0 * h);
                assert!((fd - g[(r, c)]).abs() < 1e-5 * fd.abs().max(1.0), "{crit:?} ({r},{c}): {fd} vs {}", g[(r, c)]);
            }
        }
    }

    #[test]
    fn scaling_leaves_equilibrated_cond_and_shifts_logdet() {
        let w0 = w();
        let mut w1 = w0.clone();
        w1.column_mut(1).scale_mut(1e3);
        let (i0, i1) = (Information::of(&w0), Information::of(&w1));
        assert!((i0.cond() - i1.cond()).abs() < 1e-9 * i0.cond());
        assert!((i1.logdet() - i0.logdet() - 2.0 * 1e3f64.ln()).abs() < 1e-9);
        assert!(i1.cond_unscaled() > 10.0 * i0.cond_unscaled());
    }
}
