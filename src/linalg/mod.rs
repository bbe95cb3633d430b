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
