//! Damped Newton on the consistent problem, followed along a decreasing weight.
//!
//! Why Newton by hand and not a conic solver: the problem is a smooth convex function on a
//! small space (under a hundred standard parameters, the data already reduced to its
//! triangular factor), every term's Hessian is exact and cheap (the entropic divergence's is
//! `tr(J^-1 E_k J^-1 E_l)`), and each term is self-concordant, so damped Newton with a
//! backtracking line search that never leaves the physical set converges in a few steps per
//! weight; a conic solver would need the SDP cone (and BLAS/LAPACK) for the same answer.
//! The decreasing weights are a path from the prior (a large weight) to the data: each
//! solution is the next one's start, as in an interior-point method.

use super::problem::Problem;
use crate::error::{Error, Result};
use crate::linalg::cholesky_in_place;
use nalgebra::{DMatrix, DVector};

/// The most Newton steps at one weight.
const MAX_STEPS: usize = 200;

/// Minimise `F` at weight `lambda` from the feasible `x`; returns the steps taken.
pub(crate) fn minimise(pb: &Problem, lambda: f64, x: &mut [f64]) -> Result<usize> {
    let nx = pb.len();
    let mut g = DVector::zeros(nx);
    let mut h = DMatrix::zeros(nx, nx);
    let mut l = DMatrix::zeros(nx, nx);
    let mut trial = x.to_vec();
    for step in 0..MAX_STEPS {
        let f = pb.derivatives(x, lambda, &mut g, &mut h).ok_or_else(|| Error::numerical("the consistent solve left the physical set (a bug: the line search keeps it inside)"))?;
        // Jacobi scaling: the parameters' units differ by orders of magnitude.
        let d: Vec<f64> = (0..nx).map(|i| if h[(i, i)] > 0.0 { 1.0 / h[(i, i)].sqrt() } else { 1.0 }).collect();
        for i in 0..nx {
            for k in 0..nx {
                h[(i, k)] *= d[i] * d[k];
            }
        }
        let mut ridge = 1e-12;
        loop {
            for i in 0..nx {
                h[(i, i)] += ridge;
            }
            if cholesky_in_place(&h, &mut l).is_ok() {
                break;
            }
            ridge *= 100.0;
            if ridge > 1.0 {
                return Err(Error::numerical("the consistent solve's Hessian is not positive definite"));
            }
        }
        let mut dx: Vec<f64> = (0..nx).map(|i| -g[i] * d[i]).collect();
        crate::linalg::cholesky_solve(&l, &mut dx);
        for i in 0..nx {
            dx[i] *= d[i];
        }
        let decrement: f64 = -(0..nx).map(|i| g[i] * dx[i]).sum::<f64>();
        if !(decrement.is_finite()) {
            return Err(Error::numerical("the consistent solve produced a non-finite step"));
        }
        if decrement <= tolerance(lambda, f) {
            return Ok(step);
        }
        let mut t = 1.0;
        loop {
            for i in 0..nx {
                trial[i] = x[i] + t * dx[i];
            }
            if let Some(ft) = pb.value(&trial, lambda) {
                if ft <= f - 0.25 * t * decrement {
                    break;
                }
            }
            t *= 0.5;
            if t < 1e-14 {
                // No decrease left at this precision: converged as far as doubles allow.
                if decrement <= 1e3 * tolerance(lambda, f) {
                    return Ok(step);
                }
                return Err(Error::numerical(format!("the consistent solve stalled at weight {lambda:.1e} (Newton decrement {decrement:.3e} for F = {f:.3e})")));
            }
        }
        x.copy_from_slice(&trial);
    }
    Err(Error::numerical(format!("the consistent solve did not converge in {MAX_STEPS} Newton steps at weight {lambda:.1e}")))
}

/// The Newton decrement (`-g' dx`, twice the predicted decrease) at which a weight's
/// solve stops: a ten-thousandth of the weight (the regulariser's own scale; the fit's
/// relative error is then exact to far better than the 1 % the automatic weight works
/// with) or 1e-13 of `F`.
fn tolerance(lambda: f64, f: f64) -> f64 {
    (2e-4 * lambda).max(2e-13 * f.abs()) + 1e-30
}

/// One point of the path.
#[derive(Debug, Clone)]
pub(crate) struct Stage {
    pub lambda: f64,
    pub x: Vec<f64>,
    /// Squared relative error.
    pub fit: f64,
}

/// The solutions along `lambdas` (decreasing), each started from the previous one.
/// [`path`] as far as Newton converges: the stages solved, and the error at the first weight
/// it could not solve (none when every weight was solved). An error at the first weight is
/// the path's error.
pub(crate) fn path_until_failure(pb: &Problem, start: &[f64], lambdas: &[f64], steps: &mut usize) -> Result<(Vec<Stage>, Option<(f64, Error)>)> {
    let mut x = start.to_vec();
    let mut out = Vec::with_capacity(lambdas.len());
    for &lambda in lambdas {
        match minimise(pb, lambda, &mut x) {
            Ok(k) => *steps += k,
            Err(e) if out.is_empty() => return Err(e),
            Err(e) => return Ok((out, Some((lambda, e)))),
        }
        out.push(Stage { lambda, x: x.clone(), fit: pb.fit(&x) });
    }
    Ok((out, None))
}

pub(crate) fn path(pb: &Problem, start: &[f64], lambdas: &[f64], steps: &mut usize) -> Result<Vec<Stage>> {
    let mut x = start.to_vec();
    let mut out = Vec::with_capacity(lambdas.len());
    for &lambda in lambdas {
        *steps += minimise(pb, lambda, &mut x)?;
        out.push(Stage { lambda, x: x.clone(), fit: pb.fit(&x) });
    }
    Ok(out)
}
