//! Least squares by QR, never by the normal equations (which square the condition number).

use super::LinalgError;
use nalgebra::{DMatrix, DVector};

/// The triangular factor `R` of `m = Q R`, padded with zero rows to `ncols x ncols` when `m`
/// has fewer rows than columns. Any `R` with `R' R = m' m` serves the functions below, so
/// factors of row blocks may be stacked and factored again.
pub fn triangular_factor(m: DMatrix<f64>) -> DMatrix<f64> {
    let c = m.ncols();
    let r = m.qr().r();
    if r.nrows() < c {
        let mut full = DMatrix::zeros(c, c);
        full.rows_mut(0, r.nrows()).copy_from(&r);
        full
    } else {
        r
    }
}

/// A block of rows of `W` and the only columns that can be non-zero in it.
#[derive(Debug, Clone)]
pub struct RowBlock {
    pub rows: std::ops::Range<usize>,
    pub cols: Vec<usize>,
}

/// The triangular factor of `[W | y]` (or of `W`) from the QR of each block of rows on its
/// non-zero columns, stacked and factored again: the same `R' R = W' W` as one QR of the
/// whole (rows outside every block must be zero), at a fraction of its cost when the blocks
/// are sparse (a joint's rows see only its subtree's parameters).
pub fn stacked_factor(w: &DMatrix<f64>, y: Option<&DVector<f64>>, blocks: &[RowBlock]) -> DMatrix<f64> {
    let p = w.ncols();
    let extra = usize::from(y.is_some());
    let total: usize = blocks.iter().map(|b| (b.cols.len() + extra).min(b.rows.len())).sum();
    let mut stacked = DMatrix::zeros(total, p + extra);
    let mut base = 0;
    for b in blocks.iter().filter(|b| !b.cols.is_empty() && !b.rows.is_empty()) {
        let k = b.cols.len() + extra;
        let rows = b.rows.len();
        let mut block = DMatrix::zeros(rows, k);
        for (q, &c) in b.cols.iter().enumerate() {
            block.set_column(q, &w.column(c).rows(b.rows.start, rows));
        }
        if let Some(y) = y {
            block.set_column(b.cols.len(), &y.rows(b.rows.start, rows));
        }
        let rj = block.qr().r();
        let kr = rj.nrows();
        for (q, &c) in b.cols.iter().enumerate() {
            stacked.view_mut((base, c), (kr, 1)).copy_from(&rj.column(q));
        }
        if y.is_some() {
            stacked.view_mut((base, p), (kr, 1)).copy_from(&rj.column(b.cols.len()));
        }
        base += kr;
    }
    triangular_factor(stacked.rows(0, base).into_owned())
}

/// `min ||y - W_c x||` over the columns `cols` of `W`, from the triangular factor `r_aug` of
/// `[W | y]` (`p + 1` columns, `y` last): `||y - W_c x|| = ||r_y - R_c x||`, so only the small
/// system is factored again.
#[derive(Debug, Clone)]
pub struct TriangularLs {
    /// The solution on `cols`, in their order.
    pub x: DVector<f64>,
    /// The upper-triangular `R` of `R_c` (`b x b`).
    pub r: DMatrix<f64>,
}

impl TriangularLs {
    pub fn solve(r_aug: &DMatrix<f64>, cols: &[usize]) -> Result<TriangularLs, LinalgError> {
        let p = r_aug.ncols() - 1;
        let small = r_aug.view((0, 0), (p + 1, p)).select_columns(cols);
        let qr = small.qr();
        let r = qr.r();
        let mut qty = r_aug.column(p).into_owned();
        qr.q_tr_mul(&mut qty);
        let b = cols.len();
        let x = solve_upper(&r, &qty.rows(0, b).into_owned())?;
        Ok(TriangularLs { x, r })
    }

    /// `sqrt(diag((R' R)^-1))`: the row norms of `R^-1` (paper eq. 9 without `sigma_rho`).
    pub fn inverse_row_norms(&self) -> Result<Vec<f64>, LinalgError> {
        let b = self.r.nrows();
        let rinv = solve_upper_matrix(&self.r, &DMatrix::identity(b, b))?;
        Ok((0..b).map(|k| rinv.row(k).norm()).collect())
    }

    /// `sigma_max / sigma_min` of `R_c` (that of `W_c`).
    pub fn condition_number(&self) -> f64 {
        let sv = self.r.clone().singular_values();
        sv.max() / sv.min()
    }
}

fn check_diagonal(r: &DMatrix<f64>) -> Result<(), LinalgError> {
    for i in 0..r.nrows().min(r.ncols()) {
        let v = r[(i, i)];
        if v == 0.0 || !v.is_finite() {
            return Err(LinalgError::Singular { index: i, value: v });
        }
    }
    Ok(())
}

fn solve_upper(r: &DMatrix<f64>, b: &DVector<f64>) -> Result<DVector<f64>, LinalgError> {
    check_diagonal(r)?;
    r.solve_upper_triangular(b).ok_or(LinalgError::Singular { index: 0, value: 0.0 })
}

fn solve_upper_matrix(r: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    check_diagonal(r)?;
    r.solve_upper_triangular(b).ok_or(LinalgError::Singular { index: 0, value: 0.0 })
}

/// `min ||A X - B||` for full-column-rank `A` (every column of `B` a right-hand side).
pub fn lstsq(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    if a.nrows() < a.ncols() {
        return Err(LinalgError::TooFewRows { rows: a.nrows(), cols: a.ncols() });
    }
    let qr = a.clone().qr();
    let rhs = qr.q().transpose() * b;
    solve_upper_matrix(&qr.r(), &rhs)
}

/// Condition number `sigma_max / sigma_min` of a tall matrix, from the R of its QR.
pub fn condition_number(w: &DMatrix<f64>) -> f64 {
    let sv = w.clone().qr().r().singular_values();
    sv.max() / sv.min()
}
