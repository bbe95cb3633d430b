//! The triangular factor of a matrix whose rows arrive a few at a time (the observation rows
//! of a long log, decimated block by block): `R' R = A' A` over the rows pushed so far,
//! without `A`.
//!
//! Rows are gathered into a buffer of at least four times the width, which is then stacked
//! under `R` and factored by Householder QR: the QR of `[R; B]` costs about that of `B` alone
//! once `B` is a few times taller than `R`, so the stream costs little more than one QR of
//! the whole matrix. nalgebra has no row update of a QR factor, hence this type.

use nalgebra::DMatrix;

/// An upper-triangular `R` with `R' R = A' A` for the rows of `A` pushed so far.
#[derive(Debug, Clone)]
pub struct RowFactor {
    cols: usize,
    /// `[R; pending rows]`: the first `kept` rows hold `R`, then `pending` rows wait.
    stack: DMatrix<f64>,
    kept: usize,
    pending: usize,
    /// Rows pushed in all.
    rows: usize,
}

impl RowFactor {
    /// A factor of `cols` columns and no rows yet.
    pub fn new(cols: usize) -> RowFactor {
        let buffer = (4 * cols).max(64);
        RowFactor { cols, stack: DMatrix::zeros(cols + buffer, cols), kept: 0, pending: 0, rows: 0 }
    }

    /// Append one row (`cols` long).
    pub fn push(&mut self, row: &[f64]) {
        assert_eq!(row.len(), self.cols, "a row of the factor's width");
        if self.kept + self.pending == self.stack.nrows() {
            self.fold();
        }
        let at = self.kept + self.pending;
        for (c, v) in row.iter().enumerate() {
            self.stack[(at, c)] = *v;
        }
        self.pending += 1;
        self.rows += 1;
    }

    /// The rows pushed so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// QR of `[R; pending]` into `R`.
    fn fold(&mut self) {
        let used = self.kept + self.pending;
        if self.pending == 0 || self.cols == 0 {
            return;
        }
        let r = self.stack.rows(0, used).into_owned().qr().r();
        let k = r.nrows();
        self.stack.rows_mut(0, k).copy_from(&r);
        self.kept = k;
        self.pending = 0;
    }

    /// The `cols x cols` upper-triangular factor (zero rows below the rank when fewer rows
    /// than columns were pushed).
    pub fn finish(mut self) -> DMatrix<f64> {
        self.fold();
        let mut out = DMatrix::zeros(self.cols, self.cols);
        out.rows_mut(0, self.kept).copy_from(&self.stack.rows(0, self.kept));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `R' R = A' A` to round-off for any row count (fewer rows than columns, exactly a
    /// buffer, many buffers), against the QR of the whole matrix.
    #[test]
    fn the_streamed_factor_has_the_gram_matrix_of_the_rows() {
        for (cols, rows) in [(3, 2), (5, 5), (4, 64 + 4), (7, 1000), (1, 300)] {
            let a = DMatrix::from_fn(rows, cols, |i, j| ((i * 31 + j * 17) as f64 * 0.37).sin() + if i == j { 2.0 } else { 0.0 });
            let mut f = RowFactor::new(cols);
            for i in 0..rows {
                f.push(a.row(i).transpose().as_slice());
            }
            assert_eq!(f.rows(), rows);
            let r = f.finish();
            assert_eq!(r.shape(), (cols, cols));
            for i in 0..cols {
                for j in 0..i {
                    assert_eq!(r[(i, j)], 0.0, "upper triangular");
                }
            }
            let (g, h) = (a.transpose() * &a, r.transpose() * &r);
            assert!((&g - &h).norm() <= 1e-12 * g.norm(), "{cols} x {rows}: {}", (&g - &h).norm());
        }
    }
}
