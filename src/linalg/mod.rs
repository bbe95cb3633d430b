//! Dense numerics in one place: the rank-revealing QR that decides base parameters and
//! identifiability, least squares from a triangular factor, the Cholesky factorisation of the
//! inertia matrix, condition numbers. Errors are typed here ([`LinalgError`]) and turned into
//! prose, with the quantity named, where the caller knows what the matrix is.

mod cholesky;
mod lstsq;
mod priority;
mod qr;
mod rows;

pub use cholesky::{cholesky_in_place, cholesky_solve, is_positive_definite};
pub use lstsq::{condition_number, lstsq, stacked_factor, triangular_factor, RowBlock, TriangularLs};
pub use priority::{priority_split, PrioritySplit};
pub use qr::{rank_revealing_qr, ColumnSplit, Pivoting};
pub use rows::RowFactor;

/// `x . y` in four independent sums (vectorisable; a single running sum is a chain of
/// dependent additions).
#[inline]
pub fn dot(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (xa, xr) = x.split_at(x.len() / 4 * 4);
    let (ya, yr) = y.split_at(xa.len());
    for (a, b) in xa.chunks_exact(4).zip(ya.chunks_exact(4)) {
        for l in 0..4 {
            acc[l] += a[l] * b[l];
        }
    }
    acc.iter().sum::<f64>() + xr.iter().zip(yr).map(|(a, b)| a * b).sum::<f64>()
}

/// A numerical failure, in terms of the matrix (the caller names what the matrix is).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum LinalgError {
    /// A Cholesky pivot that is not positive (`index` 0-based).
    #[error("not positive definite (pivot {pivot} at index {index})")]
    NotPositive { index: usize, pivot: f64 },
    /// A triangular factor with a zero (or non-finite) diagonal entry.
    #[error("singular (diagonal entry {index} of the triangular factor is {value})")]
    Singular { index: usize, value: f64 },
    /// More unknowns than equations.
    #[error("{rows} rows for {cols} unknowns")]
    TooFewRows { rows: usize, cols: usize },
}
