//! The priority-order rank decision of the base parameters on large observation matrices,
//! by blocks of columns: each block is orthogonalised against the basis kept so far by two
//! passes of classical Gram-Schmidt written as matrix products ("twice is enough"), then
//! column by column inside the block. The same decisions as [`rank_revealing_qr`]
//! (`Pivoting::Priority`) at the speed of matrix products, and the regrouping coefficients
//! from the triangular factor without a second QR.
//!
//! [`rank_revealing_qr`]: super::rank_revealing_qr

use super::dot;
use nalgebra::DMatrix;

/// The columns kept (independent) and regrouped (dependent), in priority order, with
/// `beta` such that `W[:, dependent] = W[:, independent] beta` (unscaled columns).
#[derive(Debug, Clone)]
pub struct PrioritySplit {
    pub independent: Vec<usize>,
    pub dependent: Vec<usize>,
    /// Residual norm of each column, relative to its own norm, when it was examined.
    pub residual: Vec<f64>,
    /// `b x d`, columns in the order of `dependent`, rows in the order of `independent`.
    pub beta: DMatrix<f64>,
}


/// The orthonormal basis kept so far (the first `kept` columns of `q`), with its transpose
/// beside it so that `Q' C` is a plain matrix product (nalgebra's `tr_mul` runs column dot
/// products, ten times slower here).
struct Basis {
    q: DMatrix<f64>,
    qt: DMatrix<f64>,
    kept: usize,
}

impl Basis {
    fn new(rows: usize, cols: usize) -> Basis {
        Basis { q: DMatrix::zeros(rows, rows.min(cols)), qt: DMatrix::zeros(rows.min(cols), rows), kept: 0 }
    }

    /// Two passes of `C <- C - Q (Q' C)` against the basis; the coefficients removed.
    fn project_out(&self, c: &mut DMatrix<f64>) -> DMatrix<f64> {
        let mut proj = DMatrix::<f64>::zeros(self.kept, c.ncols());
        if self.kept > 0 {
            let (qk, qtk) = (self.q.columns(0, self.kept), self.qt.rows(0, self.kept));
            for _ in 0..2 {
                let p = qtk * &*c;
                *c -= qk * &p;
                proj += p;
            }
        }
        proj
    }

    /// `v` orthogonalised (twice) against the basis columns `from..kept`, the coefficients
    /// added to `pc`.
    fn project_out_since(&self, from: usize, v: &mut [f64], pc: &mut [f64]) {
        let rows = self.q.nrows();
        for _ in 0..2 {
            for i in from..self.kept {
                let qi = &self.q.as_slice()[i * rows..(i + 1) * rows];
                let d = dot(qi, v);
                for (x, y) in v.iter_mut().zip(qi) {
                    *x -= d * y;
                }
                pc[i] += d;
            }
        }
    }

    fn is_full(&self) -> bool {
        self.kept >= self.q.ncols()
    }

    /// Keep `v / r` as the next basis column.
    fn push(&mut self, v: &[f64], r: f64) {
        let rows = self.q.nrows();
        let kept = self.kept;
        for (i, (dst, x)) in self.q.as_mut_slice()[kept * rows..(kept + 1) * rows].iter_mut().zip(v).enumerate() {
            *dst = x / r;
            self.qt[(kept, i)] = x / r;
        }
        self.kept += 1;
    }
}

/// Split the columns of `w` in priority order: a unit-norm column is dependent when the part
/// of it orthogonal to the columns kept before it has norm below `tol` (columns of norm below
/// `zero_tol` times the largest are zero and always dependent). `block` columns at a time.
pub fn priority_split(w: &DMatrix<f64>, tol: f64, zero_tol: f64, block: usize) -> PrioritySplit {
    let (rows, cols) = w.shape();
    let norms: Vec<f64> = (0..cols).map(|c| w.column(c).norm()).collect();
    let max_norm = norms.iter().cloned().fold(0.0, f64::max);
    let zero = |c: usize| !(norms[c] > zero_tol * max_norm && norms[c] > 0.0);
    let mut basis = Basis::new(rows, cols);
    // The coefficients on the basis of every dependent column when examined, and of the kept
    // ones: R[i][j] = r_kept[j][i] (upper triangle).
    let mut coef: Vec<Vec<f64>> = vec![Vec::new(); cols];
    let mut r_kept: Vec<Vec<f64>> = Vec::new();
    let (mut independent, mut dependent) = (Vec::new(), Vec::new());
    let mut residual = vec![0.0; cols];
    for b0 in (0..cols).step_by(block.max(1)) {
        let b1 = (b0 + block.max(1)).min(cols);
        let mut c = DMatrix::<f64>::zeros(rows, b1 - b0);
        for (k, col) in (b0..b1).enumerate() {
            if !zero(col) {
                c.set_column(k, &(w.column(col) / norms[col]));
            }
        }
        let before = basis.kept;
        let proj = basis.project_out(&mut c);
        for (k, col) in (b0..b1).enumerate() {
            let mut v: Vec<f64> = c.column(k).iter().copied().collect();
            let mut pc: Vec<f64> = proj.column(k).iter().copied().collect();
            pc.resize(basis.kept, 0.0);
            // Inside the block: against the columns of it kept so far.
            basis.project_out_since(before, &mut v, &mut pc);
            let r = dot(&v, &v).sqrt();
            residual[col] = if zero(col) { 0.0 } else { r };
            if !zero(col) && r > tol && !basis.is_full() {
                basis.push(&v, r);
                pc.push(r);
                r_kept.push(pc);
                independent.push(col);
            } else {
                coef[col] = pc;
                dependent.push(col);
            }
        }
    }
    let beta = regrouping(&r_kept, &coef, &independent, &dependent, &norms, zero);
    PrioritySplit { independent, dependent, residual, beta }
}

/// `beta = D1^-1 R^-1 C diag(|w_d|)` (unscaled columns), one triangular solve for all the
/// dependent columns; a zero column regroups onto nothing.
fn regrouping(r_kept: &[Vec<f64>], coef: &[Vec<f64>], independent: &[usize], dependent: &[usize], norms: &[f64], zero: impl Fn(usize) -> bool) -> DMatrix<f64> {
    let b = independent.len();
    let mut r = DMatrix::zeros(b, b);
    for (j, rj) in r_kept.iter().enumerate() {
        for (i, v) in rj.iter().enumerate() {
            r[(i, j)] = *v;
        }
    }
    let mut c = DMatrix::zeros(b, dependent.len());
    for (k, &d) in dependent.iter().enumerate() {
        if !zero(d) {
            for (i, v) in coef[d].iter().enumerate() {
                c[(i, k)] = *v;
            }
        }
    }
    let mut beta = r.solve_upper_triangular(&c).unwrap_or_else(|| DMatrix::zeros(b, dependent.len()));
    for (k, &d) in dependent.iter().enumerate() {
        for i in 0..b {
            beta[(i, k)] *= norms[d] / norms[independent[i]];
        }
    }
    beta
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::{rank_revealing_qr, Pivoting};
    use rand::{Rng, SeedableRng};

    /// A 700 x 600 matrix of rank 400: random columns, zero columns, and columns that are
    /// combinations of earlier ones, in random order.
    fn deficient() -> DMatrix<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut w = DMatrix::<f64>::zeros(700, 600);
        let mut made = 0;
        for c in 0..600 {
            match rng.random_range(0..10) {
                0 if c > 0 => {} // zero
                1..=3 if made > 3 => {
                    let col: nalgebra::DVector<f64> = (0..3).map(|_| w.column(rng.random_range(0..c)) * rng.random_range(-2.0..2.0)).sum();
                    w.set_column(c, &col);
                }
                _ if made < 400 => {
                    w.set_column(c, &nalgebra::DVector::from_fn(700, |_, _| rng.random_range(-1.0..1.0) * 10f64.powi(rng.random_range(-3..3))));
                    made += 1;
                }
                _ => {}
            }
        }
        w
    }

    #[test]
    fn every_block_size_makes_the_qr_decisions_and_regroups_exactly() {
        let w = deficient();
        let qr = rank_revealing_qr(&w, 1e-8, 1e-10, Pivoting::Priority);
        for block in [1, 32, 128, 600] {
            let s = priority_split(&w, 1e-8, 1e-10, block);
            assert_eq!(s.independent, qr.independent, "block {block}");
            assert_eq!(s.dependent, qr.dependent, "block {block}");
            // W[:, dependent] = W[:, independent] beta.
            let wi = w.select_columns(&s.independent);
            let wd = w.select_columns(&s.dependent);
            let err = (&wi * &s.beta - &wd).amax() / w.amax();
            assert!(err < 1e-10, "block {block}: {err:e}");
        }
    }
}
