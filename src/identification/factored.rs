//! The observation matrix `W` held whole, or, for a log too long for that, only as the
//! triangular factors of its row blocks (paper eq. 6-7 solved by QR without `W`).
//!
//! Every statistic of the identification follows from the factors: the LS solution and its
//! standard deviations from their stack, the residual of any `chi` on a block from
//! `||R_b [chi; -1]||`, its sum from the block's column sums. Only the estimate `W chi` (the
//! report's plot) needs the rows, and is computed by one more pass over the log.

use crate::linalg::{triangular_factor, RowBlock, RowFactor};
use nalgebra::{DMatrix, DVector};
use std::ops::Range;

/// `W` of an observation.
#[derive(Debug, Clone)]
pub enum ObservationMatrix {
    /// Every row.
    Dense(DMatrix<f64>),
    /// `W` never held: per block of rows (each joint of each experiment), the factor of
    /// `[W_b | y_b]` on the block's structurally non-zero columns.
    Factored { cols: usize, blocks: Vec<FactoredBlock> },
}

/// One block of rows of a factored observation.
#[derive(Debug, Clone)]
pub struct FactoredBlock {
    pub rows: Range<usize>,
    /// The columns of `W` the block's factor holds, in its order (`y` after them).
    pub cols: Vec<usize>,
    /// Upper triangular, `(c + 1) x (c + 1)`: `F' F = [W_b | y_b]' [W_b | y_b]` over the rows
    /// used.
    pub factor: DMatrix<f64>,
    /// Column sums of `[W_b | y_b]` over the rows used.
    pub sums: Vec<f64>,
    /// Rows used.
    pub used: usize,
}

impl ObservationMatrix {
    /// The number of columns (parameters).
    pub fn ncols(&self) -> usize {
        match self {
            ObservationMatrix::Dense(w) => w.ncols(),
            ObservationMatrix::Factored { cols, .. } => *cols,
        }
    }

    /// `W` when it is held.
    pub fn dense(&self) -> Option<&DMatrix<f64>> {
        match self {
            ObservationMatrix::Dense(w) => Some(w),
            ObservationMatrix::Factored { .. } => None,
        }
    }
}

impl FactoredBlock {
    /// The factor of the rows `b.rows` of `[w | y]` that are `used`, on `b.cols`.
    pub fn of_rows(w: &DMatrix<f64>, y: &DVector<f64>, b: &RowBlock, used: &[bool]) -> FactoredBlock {
        let mut acc = BlockAccumulator::new(b.rows.clone(), b.cols.clone());
        let mut row = vec![0.0; b.cols.len() + 1];
        for r in b.rows.clone().filter(|r| used[*r]) {
            for (x, &c) in row.iter_mut().zip(&b.cols) {
                *x = w[(r, c)];
            }
            row[b.cols.len()] = y[r];
            acc.push(&row);
        }
        acc.finish()
    }

    /// `||y_b - W_b chi||^2` over the rows used (`chi`: every parameter).
    pub fn residual_sq(&self, chi: &[f64]) -> f64 {
        let c = self.cols.len();
        let mut x = DVector::zeros(c + 1);
        for (k, &col) in self.cols.iter().enumerate() {
            x[k] = chi[col];
        }
        x[c] = -1.0;
        (&self.factor * x).norm_squared()
    }

    /// `sum(y_b - W_b chi)` over the rows used.
    pub fn residual_sum(&self, chi: &[f64]) -> f64 {
        let c = self.cols.len();
        self.sums[c] - self.cols.iter().enumerate().map(|(k, &col)| self.sums[k] * chi[col]).sum::<f64>()
    }

    /// `||y_b||^2` over the rows used.
    pub fn y_sq(&self) -> f64 {
        let c = self.cols.len();
        self.factor.column(c).norm_squared()
    }

    /// The block with every row scaled by `g` (IDIM-WLS).
    pub fn scaled(&self, g: f64) -> FactoredBlock {
        FactoredBlock { factor: &self.factor * g, sums: self.sums.iter().map(|s| s * g).collect(), ..self.clone() }
    }
}

/// The factor of `[W | y]` (`p + 1` columns) from the blocks' factors stacked (the same
/// `R' R` as [`stacked_factor`](crate::linalg::stacked_factor) of the rows), and the column
/// sums of `[W | y]`.
pub fn stacked(blocks: &[FactoredBlock], p: usize) -> (DMatrix<f64>, Vec<f64>) {
    let total: usize = blocks.iter().map(|b| b.cols.len() + 1).sum();
    let mut s = DMatrix::zeros(total, p + 1);
    let mut sums = vec![0.0; p + 1];
    let mut base = 0;
    for b in blocks {
        let k = b.cols.len();
        for (q, &c) in b.cols.iter().enumerate() {
            s.view_mut((base, c), (k + 1, 1)).copy_from(&b.factor.column(q));
            sums[c] += b.sums[q];
        }
        s.view_mut((base, p), (k + 1, 1)).copy_from(&b.factor.column(k));
        sums[p] += b.sums[k];
        base += k + 1;
    }
    (triangular_factor(s), sums)
}

/// A [`FactoredBlock`] whose rows arrive one at a time.
pub struct BlockAccumulator {
    rows: Range<usize>,
    cols: Vec<usize>,
    factor: RowFactor,
    sums: Vec<f64>,
}

impl BlockAccumulator {
    pub fn new(rows: Range<usize>, cols: Vec<usize>) -> BlockAccumulator {
        let k = cols.len() + 1;
        BlockAccumulator { rows, cols, factor: RowFactor::new(k), sums: vec![0.0; k] }
    }

    /// A used row of `[W_b | y_b]` on the block's columns, `y` last.
    pub fn push(&mut self, row: &[f64]) {
        for (s, v) in self.sums.iter_mut().zip(row) {
            *s += v;
        }
        self.factor.push(row);
    }

    pub fn finish(self) -> FactoredBlock {
        let used = self.factor.rows();
        FactoredBlock { rows: self.rows, cols: self.cols, factor: self.factor.finish(), sums: self.sums, used }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::stacked_factor;

    /// The stacked factors give the Gram matrix and column sums of the rows used, and each
    /// block's residual that of the rows.
    #[test]
    fn factors_carry_the_rows_statistics() {
        let (rows, p) = (300, 5);
        let w = DMatrix::from_fn(rows, p, |i, j| if (i < 150) == (j < 3) || j == 4 { ((i * 7 + j * 13) as f64 * 0.31).sin() } else { 0.0 });
        let y = DVector::from_fn(rows, |i, _| ((i * 3) as f64 * 0.17).cos());
        let used: Vec<bool> = (0..rows).map(|i| i % 7 != 3).collect();
        let (mut wu, mut yu) = (w.clone(), y.clone());
        for i in (0..rows).filter(|i| !used[*i]) {
            wu.row_mut(i).fill(0.0);
            yu[i] = 0.0;
        }
        let blocks = [RowBlock { rows: 0..150, cols: vec![0, 1, 2, 4] }, RowBlock { rows: 150..300, cols: vec![3, 4] }];
        let f: Vec<FactoredBlock> = blocks.iter().map(|b| FactoredBlock::of_rows(&w, &y, b, &used)).collect();
        let (r, sums) = stacked(&f, p);
        let dense = stacked_factor(&wu, Some(&yu), &blocks);
        let (g, h) = (r.transpose() * &r, dense.transpose() * &dense);
        assert!((&g - &h).norm() <= 1e-12 * g.norm());
        for c in 0..p {
            assert!((sums[c] - wu.column(c).sum()).abs() <= 1e-12 * rows as f64);
        }
        assert!((sums[p] - yu.sum()).abs() <= 1e-12 * rows as f64);
        let chi = [0.3, -1.0, 2.0, 0.5, 0.25];
        for (b, fb) in blocks.iter().zip(&f) {
            let e: Vec<f64> = b.rows.clone().map(|i| yu[i] - (0..p).map(|c| wu[(i, c)] * chi[c]).sum::<f64>()).collect();
            let ss: f64 = e.iter().map(|x| x * x).sum();
            assert!((fb.residual_sq(&chi) - ss).abs() <= 1e-12 * ss);
            assert!((fb.residual_sum(&chi) - e.iter().sum::<f64>()).abs() <= 1e-11);
            assert!((fb.y_sq() - b.rows.clone().map(|i| yu[i] * yu[i]).sum::<f64>()).abs() <= 1e-12 * rows as f64);
            assert_eq!(fb.used, b.rows.clone().filter(|i| used[*i]).count());
        }
    }
}
