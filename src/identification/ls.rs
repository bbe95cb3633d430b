//! Least squares by QR (never by the normal equations) with the standard deviations of
//! paper eq. 7-10, and the identifiability check that keeps unexcited parameters out.

use super::config::SigmaEstimate;
use crate::linalg::{rank_revealing_qr, stacked_factor, triangular_factor, Pivoting, RowBlock, TriangularLs};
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
    /// For each parameter not excited on this data whose column is not zero: its column as a
    /// combination of the excited ones, `w_d = sum_k c_k w_k` (so each of those estimates
    /// `chi_k + c_k chi_d`): the data-dependent regrouping.
    pub confounded: Vec<(usize, Vec<(usize, f64)>)>,
}

impl LsSolution {
    /// `%sigma` (eq. 10); `None` for a zero or unexcited estimate.
    pub fn std_pct(&self, i: usize) -> Option<f64> {
        (self.excited[i] && self.values[i] != 0.0).then(|| 100.0 * self.std[i] / self.values[i].abs())
    }
}

/// Solve by Householder QR on the excited columns.
pub fn solve(w: &DMatrix<f64>, y: &DVector<f64>, sigma: SigmaEstimate, rank_tol: f64) -> Result<LsSolution> {
    check_finite(w, y)?;
    let mut aug = DMatrix::zeros(w.nrows(), w.ncols() + 1);
    aug.columns_mut(0, w.ncols()).copy_from(w);
    aug.set_column(w.ncols(), y);
    solve_factored(&triangular_factor(aug), w, y, None, sigma, rank_tol)
}

/// [`solve`] for a system whose non-zero entries lie in `blocks` of rows and columns (the
/// rows of each joint of each experiment), factored block by block; rows not `used` are zero
/// and do not count in the statistics.
pub fn solve_blocks(w: &DMatrix<f64>, y: &DVector<f64>, blocks: &[RowBlock], used: &[bool], sigma: SigmaEstimate, rank_tol: f64) -> Result<LsSolution> {
    Ok(solve_blocks_factored(w, y, blocks, used, sigma, rank_tol)?.0)
}

/// [`solve_blocks`] with the triangular factor of `[W | y]` it solved from.
pub fn solve_blocks_factored(w: &DMatrix<f64>, y: &DVector<f64>, blocks: &[RowBlock], used: &[bool], sigma: SigmaEstimate, rank_tol: f64) -> Result<(LsSolution, DMatrix<f64>)> {
    check_finite(w, y)?;
    let r_aug = stacked_factor(w, Some(y), blocks);
    let s = solve_factored(&r_aug, w, y, Some(used), sigma, rank_tol)?;
    Ok((s, r_aug))
}

fn check_finite(w: &DMatrix<f64>, y: &DVector<f64>) -> Result<()> {
    if let Some(i) = w.iter().chain(y.iter()).position(|v| !v.is_finite()) {
        return Err(Error::numerical(format!("the observation system holds a non-finite value (entry {i})")));
    }
    Ok(())
}

/// LS from the triangular factor `r_aug` of `[W | y]` (any factor with `r_aug' r_aug =
/// [W | y]' [W | y]`, e.g. from stacked row blocks), with `W` and `y` for the residual.
///
/// Identifiability is decided on R: the orthogonal factor keeps column norms and linear
/// relations, so the (small) R decides the rank as W would. A column whose norm is below
/// `rank_tol` of the largest is round-off, not excitation. Only the small system is solved
/// again when columns are dropped: `||y - W_c chi|| = ||r_y - R_c chi||`.
pub fn solve_reduced(r_aug: &DMatrix<f64>, w: &DMatrix<f64>, y: &DVector<f64>, sigma: SigmaEstimate, rank_tol: f64) -> Result<LsSolution> {
    check_finite(w, y)?;
    solve_factored(r_aug, w, y, None, sigma, rank_tol)
}

/// The dependent (non-zero) columns of the factor `r` as combinations of the columns `cols`.
fn confounding(r: &DMatrix<f64>, cols: &[usize], dependent: &[usize], residual: &[f64]) -> Vec<(usize, Vec<(usize, f64)>)> {
    let norms: Vec<f64> = (0..r.ncols()).map(|c| r.column(c).norm()).collect();
    let max = norms.iter().cloned().fold(0.0, f64::max);
    let ri = r.select_columns(cols);
    let mut out = Vec::new();
    for &d in dependent {
        if norms[d] <= 1e-10 * max || residual[d] >= 1.0 {
            continue;
        }
        let Ok(c) = crate::linalg::lstsq(&ri, &DMatrix::from_column_slice(r.nrows(), 1, r.column(d).as_slice())) else { continue };
        // Terms that carry at least 1e-3 of the column.
        let mut terms: Vec<(usize, f64)> = cols.iter().enumerate().map(|(k, &i)| (i, c[k])).filter(|(i, v)| (v * norms[*i]).abs() > 1e-3 * norms[d]).collect();
        terms.sort_by(|a, b| (b.1 * norms[b.0]).abs().total_cmp(&(a.1 * norms[a.0]).abs()));
        out.push((d, terms));
    }
    out
}

/// [`solve_reduced`] on data already checked to be finite; the statistics over the `used`
/// rows only (all when `None`).
fn solve_factored(r_aug: &DMatrix<f64>, w: &DMatrix<f64>, y: &DVector<f64>, used: Option<&[bool]>, sigma: SigmaEstimate, rank_tol: f64) -> Result<LsSolution> {
    let r = used.map_or(w.nrows(), |u| u.iter().filter(|x| **x).count());
    solve_with(r_aug, r, sigma, rank_tol, |cols, chi| {
        let mut resid = y.clone();
        for (k, &c) in cols.iter().enumerate() {
            resid.axpy(-chi[k], &w.column(c), 1.0);
        }
        let in_use = |k: usize| used.is_none_or(|u| u[k]);
        let mean = resid.iter().enumerate().filter(|(k, _)| in_use(*k)).map(|(_, e)| e).sum::<f64>() / r as f64;
        let centred = resid.iter().enumerate().filter(|(k, _)| in_use(*k)).map(|(_, e)| (e - mean).powi(2)).sum::<f64>();
        let ss = resid.norm_squared();
        (resid.iter().copied().collect(), ss, centred)
    })
}

/// LS from the triangular factor `r_aug` of `[W | y]` alone, `W` never held (a long log's
/// observation, [`ObservationMatrix::Factored`](super::ObservationMatrix)): the residual's
/// square norm is `||r_aug [chi; -1]||^2`, its sum over the `rows` used `sum_y - sums' chi`
/// (`sums`: the column sums of `[W | y]`). The residual itself is left empty.
pub fn solve_from_factor(r_aug: &DMatrix<f64>, sums: &[f64], rows: usize, sigma: SigmaEstimate, rank_tol: f64) -> Result<LsSolution> {
    if let Some(i) = r_aug.iter().chain(sums).position(|v| !v.is_finite()) {
        return Err(Error::numerical(format!("the observation system's factor holds a non-finite value (entry {i})")));
    }
    let p = r_aug.ncols() - 1;
    solve_with(r_aug, rows, sigma, rank_tol, |cols, chi| {
        let mut x = DVector::zeros(p + 1);
        x[p] = -1.0;
        let mut sum = sums[p];
        for (k, &c) in cols.iter().enumerate() {
            x[c] = chi[k];
            sum -= sums[c] * chi[k];
        }
        let ss = (r_aug * x).norm_squared();
        let mean = sum / rows as f64;
        (Vec::new(), ss, (ss - rows as f64 * mean * mean).max(0.0))
    })
}

/// The LS of `r` rows from the factor `r_aug`, the residual's statistics from `stats(cols,
/// chi)`: the residual (or nothing), its square norm, and its square norm about its mean over
/// the rows used.
fn solve_with(r_aug: &DMatrix<f64>, r: usize, sigma: SigmaEstimate, rank_tol: f64, stats: impl FnOnce(&[usize], &DVector<f64>) -> (Vec<f64>, f64, f64)) -> Result<LsSolution> {
    let p = r_aug.ncols() - 1;
    let rw = r_aug.view((0, 0), (p + 1, p)).into_owned();
    let split = rank_revealing_qr(&rw, rank_tol, rank_tol, Pivoting::Priority);
    let mut cols = split.independent.clone();
    cols.sort_unstable();
    if cols.is_empty() {
        return Err(Error::numerical("the trajectory excites no parameter: W is zero"));
    }
    let b = cols.len();
    if r <= b {
        return Err(Error::numerical(format!("{r} rows for {b} parameters: need more rows than parameters")));
    }
    let ls = TriangularLs::solve(r_aug, &cols).map_err(|e| Error::numerical(format!("the base columns are dependent on this data: {e}")))?;
    let chi = &ls.x;
    let (residual, ss, centred) = stats(&cols, chi);
    let sigma_rho = match sigma {
        SigmaEstimate::Unbiased => (ss / (r - b) as f64).sqrt(),
        SigmaEstimate::MatlabStd => (centred / (r - 1) as f64).sqrt(),
    };
    // diag((W'W)^-1) = row norms^2 of R^-1.
    let rinv_norms = ls.inverse_row_norms().map_err(|e| Error::numerical(format!("R is {e}")))?;
    let condition_number = ls.condition_number();
    let mut values = vec![0.0; p];
    let mut std = vec![0.0; p];
    let mut excited = vec![false; p];
    for (k, &c) in cols.iter().enumerate() {
        values[c] = chi[k];
        std[c] = sigma_rho * rinv_norms[k];
        excited[c] = true;
    }
    if values.iter().chain(&std).any(|v| !v.is_finite()) || !condition_number.is_finite() {
        return Err(Error::numerical("least squares produced a non-finite value (rank-deficient data?)"));
    }
    let confounded = confounding(&rw, &cols, &split.dependent, &split.residual);
    Ok(LsSolution { values, std, excited, residual, sigma_rho, condition_number, rank: b, confounded })
}
