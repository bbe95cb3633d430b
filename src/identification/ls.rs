//! Least squares by QR (never by the normal equations) with the standard deviations of
//! paper eq. 7-10, and the identifiability check that keeps unexcited parameters out.

use super::config::SigmaEstimate;
use crate::base::{rank_revealing_qr, Pivoting};
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// The LS estimate of `Y = W chi + rho`.
#[derive(Debug, Clone)]
pub struct LsSolution {
    /// Estimates; 0 for parameters that the data do not excite.
    pub values: Vec<f64>,
    /// Standard deviations `sigma_chi_i` (eq. 9); `NaN`-free, 0 for unexcited parameters.
    pub std: Vec<f64>,
    /// Whether each column is excited (independent of the others on this data).
    pub excited: Vec<bool>,
    /// `Y - W chi`.
    pub residual: Vec<f64>,
    /// `sigma_rho` (eq. 8 or MATLAB's `std(e)`).
    pub sigma_rho: f64,
    /// Condition number of the columns of `W` used (`sigma_max / sigma_min`).
    pub condition_number: f64,
    pub rank: usize,
}

impl LsSolution {
    /// `%sigma` (eq. 10); `None` for a zero or unexcited estimate.
    pub fn std_pct(&self, i: usize) -> Option<f64> {
        (self.excited[i] && self.values[i] != 0.0).then(|| 100.0 * self.std[i] / self.values[i].abs())
    }
}

/// Solve by Householder QR on the excited columns.
pub fn solve(w: &DMatrix<f64>, y: &DVector<f64>, sigma: SigmaEstimate, rank_tol: f64) -> Result<LsSolution> {
    let (r, p) = w.shape();
    if let Some(i) = w.iter().chain(y.iter()).position(|v| !v.is_finite()) {
        return Err(Error::numerical(format!("the observation system holds a non-finite value (entry {i})")));
    }
    // Identifiability on R of W = QR: the orthogonal factor keeps column norms and linear
    // relations, so the (small) R decides the rank as W would. A column whose norm is below
    // `rank_tol` of the largest is round-off, not excitation.
    let full = w.clone().qr();
    let split = rank_revealing_qr(&full.r(), rank_tol, rank_tol, Pivoting::Priority);
    let mut cols = split.independent.clone();
    cols.sort_unstable();
    if cols.is_empty() {
        return Err(Error::numerical("the trajectory excites no parameter: W is zero"));
    }
    let b = cols.len();
    if r <= b {
        return Err(Error::numerical(format!("{r} rows for {b} parameters: need more rows than parameters")));
    }
    let we = w.select_columns(&cols);
    let qr = if b == p { full } else { we.clone().qr() };
    let rmat = qr.r();
    let mut qty = y.clone();
    qr.q_tr_mul(&mut qty);
    let rhs = qty.rows(0, b).into_owned();
    let chi = rmat
        .solve_upper_triangular(&rhs)
        .ok_or_else(|| Error::numerical("R is singular: the base columns are dependent on this data"))?;
    let resid = y - &we * &chi;
    let sigma_rho = match sigma {
        SigmaEstimate::Unbiased => (resid.norm_squared() / (r - b) as f64).sqrt(),
        SigmaEstimate::MatlabStd => {
            let mean = resid.mean();
            (resid.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (r - 1) as f64).sqrt()
        }
    };
    // diag((W'W)^-1) = row norms^2 of R^-1.
    let rinv = rmat
        .solve_upper_triangular(&DMatrix::identity(b, b))
        .ok_or_else(|| Error::numerical("R is singular"))?;
    let sv = rmat.clone().singular_values();
    let condition_number = sv.max() / sv.min();
    let mut values = vec![0.0; p];
    let mut std = vec![0.0; p];
    let mut excited = vec![false; p];
    for (k, &c) in cols.iter().enumerate() {
        values[c] = chi[k];
        std[c] = sigma_rho * rinv.row(k).norm();
        excited[c] = true;
    }
    if values.iter().chain(&std).any(|v| !v.is_finite()) || !condition_number.is_finite() {
        return Err(Error::numerical("least squares produced a non-finite value (rank-deficient data?)"));
    }
    Ok(LsSolution { values, std, excited, residual: resid.iter().copied().collect(), sigma_rho, condition_number, rank: b })
}

/// Condition number `sigma_max / sigma_min` of a tall matrix, from the R of its QR.
pub fn condition_number(w: &DMatrix<f64>) -> f64 {
    let sv = w.clone().qr().r().singular_values();
    sv.max() / sv.min()
}
