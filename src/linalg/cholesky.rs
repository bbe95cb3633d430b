//! Cholesky factorisation `A = L L'` into preallocated storage.
//!
//! Hand-written because nalgebra's `Cholesky` consumes its matrix (an allocation per call in
//! a 1 kHz loop); this one factors into a caller's matrix and allocates nothing.

use super::LinalgError;
use nalgebra::DMatrix;

/// Factor the symmetric `a` (its lower triangle is read) into the lower triangle of `l`.
pub fn cholesky_in_place(a: &DMatrix<f64>, l: &mut DMatrix<f64>) -> Result<(), LinalgError> {
    let n = a.nrows();
    debug_assert!(a.ncols() == n && l.nrows() == n && l.ncols() == n);
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        if !(d > 0.0) {
            return Err(LinalgError::NotPositive { index: j, pivot: d });
        }
        let djj = d.sqrt();
        l[(j, j)] = djj;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s / djj;
        }
    }
    Ok(())
}

/// Solve `L L' x = b` in place, `l` from [`cholesky_in_place`].
pub fn cholesky_solve(l: &DMatrix<f64>, x: &mut [f64]) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= l[(i, k)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= l[(k, i)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
}

/// Whether the symmetric `a` is positive definite (`scratch` is overwritten).
pub fn is_positive_definite(a: &DMatrix<f64>, scratch: &mut DMatrix<f64>) -> bool {
    cholesky_in_place(a, scratch).is_ok()
}
