//! The consistent solution's curvature: how much of each direction the data determine (the
//! model resolution) and the local covariance of the estimate.
//!
//! At the minimiser `x` of `F(x) = ||a x - b||^2 + lambda R(x)` a change `db` of the data
//! moves the solution by `dx = H^-1 2 a' db` (`H` the full Hessian of `F`). The fit's data
//! `b = r_y / ||Y||` carry the torque's residual noise `sigma_rho / ||Y||` in every component
//! (an orthogonal transform of the rows), so `cov(x) = (sigma_rho / ||Y||)^2 4 H^-1 h0 H^-1`
//! with `h0 = a' a`, and the identified columns `K x` have `K cov(x) K'`.

use super::problem::Problem;
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// The Cholesky factor of the Hessian at the solution, symmetrically scaled to a unit
/// diagonal (`H = D^-1 L L' D^-1`): the standard parameters span many decades.
pub(crate) struct Curvature {
    l: DMatrix<f64>,
    d: Vec<f64>,
}

impl Curvature {
    pub fn at(pb: &Problem, lambda: f64, x: &[f64]) -> Result<Curvature> {
        let nx = pb.len();
        let mut g = DVector::zeros(nx);
        let mut h = DMatrix::zeros(nx, nx);
        pb.derivatives(x, lambda, &mut g, &mut h).ok_or_else(|| Error::numerical("the consistent solution is outside the physical set"))?;
        let d: Vec<f64> = (0..nx).map(|i| if h[(i, i)] > 0.0 { 1.0 / h[(i, i)].sqrt() } else { 1.0 }).collect();
        for i in 0..nx {
            for k in 0..nx {
                h[(i, k)] *= d[i] * d[k];
            }
            h[(i, i)] += 1e-12;
        }
        let mut l = DMatrix::zeros(nx, nx);
        crate::linalg::cholesky_in_place(&h, &mut l).map_err(|e| Error::numerical(format!("the consistent solution's Hessian: {e}")))?;
        Ok(Curvature { l, d })
    }

    /// `H^-1 v`.
    fn solve(&self, v: &[f64]) -> Vec<f64> {
        let mut col: Vec<f64> = v.iter().zip(&self.d).map(|(v, d)| v * d).collect();
        crate::linalg::cholesky_solve(&self.l, &mut col);
        col.iter().zip(&self.d).map(|(c, d)| c * d).collect()
    }

    /// The diagonal of the model resolution `H^-1 H_data` (`H_data = 2 h0`): how much of each
    /// standard parameter's curvature comes from the data (1) rather than the prior (0).
    pub fn resolution(&self, pb: &Problem) -> Vec<f64> {
        let nx = pb.len();
        (0..nx)
            .map(|i| {
                // Row i of H^-1 H_data = (H^-1 e_i)' H_data (H symmetric).
                let e: Vec<f64> = (0..nx).map(|k| if k == i { 1.0 } else { 0.0 }).collect();
                let z = self.solve(&e);
                (0..nx).map(|k| z[k] * 2.0 * pb.h0[(k, i)]).sum()
            })
            .collect()
    }

    /// Each identified column's standard deviation per unit `sigma_rho`:
    /// `sqrt(4 z' h0 z) / ||Y||` with `z = H^-1 k_i` (`k_i` the column's row of `K`).
    pub fn std_per_sigma(&self, pb: &Problem) -> Vec<f64> {
        (0..pb.map.nrows())
            .map(|i| {
                let k: Vec<f64> = pb.map.row(i).iter().copied().collect();
                let z = DVector::from_vec(self.solve(&k));
                (4.0 * (z.transpose() * &pb.h0 * &z)[0] / pb.y_norm2).max(0.0).sqrt()
            })
            .collect()
    }
}
