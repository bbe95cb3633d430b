//! Rank-revealing QR with a choice of pivot rule, used to find the base parameters.
//!
//! Hand-written rather than taken from faer or nalgebra because the pivot rule is the point:
//! Khalil's regrouping (`ZZ2R = ZZ2 + YY3 + ...`) comes from keeping the columns in the
//! standard order and dropping a column only when it is a combination of those before it,
//! which no library's column-pivoted QR offers; the classic largest-norm rule is here too.
//! The matrices are small (a few hundred rows, `14 n` columns), so speed does not matter.

use nalgebra::DMatrix;

/// How the next independent column is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Pivoting {
    /// Keep columns in their given (priority) order; a column is dependent when it is a
    /// combination of the columns kept before it. Gives Khalil-style regrouping names.
    Priority,
    /// Businger-Golub: the remaining column with the largest residual norm comes next.
    LargestNorm,
}

/// Result of [`rank_revealing_qr`]: indices into the columns of the input matrix.
#[derive(Debug, Clone)]
pub struct ColumnSplit {
    /// Independent columns, in the order they were accepted.
    pub independent: Vec<usize>,
    /// Columns that are (numerically) combinations of the independent ones.
    pub dependent: Vec<usize>,
    /// Residual norm of each column, relative to its own norm, when it was examined.
    pub residual: Vec<f64>,
}

/// Split the columns of `w` into independent and dependent ones. Every column is first
/// scaled to unit norm; a column is dependent when the part of it orthogonal to the kept
/// columns has norm below `tol` (columns of norm below `zero_tol` times the largest norm are
/// zero columns and always dependent). Orthogonalization: modified Gram-Schmidt, done twice.
pub fn rank_revealing_qr(w: &DMatrix<f64>, tol: f64, zero_tol: f64, pivoting: Pivoting) -> ColumnSplit {
    let (rows, cols) = w.shape();
    let norms: Vec<f64> = (0..cols).map(|c| w.column(c).norm()).collect();
    let max_norm = norms.iter().cloned().fold(0.0, f64::max);
    let mut resid: Vec<Vec<f64>> = (0..cols)
        .map(|c| {
            let s = if norms[c] > zero_tol * max_norm && norms[c] > 0.0 { 1.0 / norms[c] } else { 0.0 };
            w.column(c).iter().map(|x| x * s).collect()
        })
        .collect();
    let mut q: Vec<Vec<f64>> = Vec::new();
    let mut done = vec![false; cols];
    let mut residual = vec![0.0; cols];
    let mut independent = Vec::new();
    let mut dependent = Vec::new();
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let project_out = |v: &mut Vec<f64>, basis: &[f64]| {
        let d: f64 = v.iter().zip(basis).map(|(a, b)| a * b).sum();
        for (x, b) in v.iter_mut().zip(basis) {
            *x -= d * b;
        }
    };
    loop {
        let next = match pivoting {
            Pivoting::Priority => (0..cols).find(|&c| !done[c]),
            Pivoting::LargestNorm => (0..cols)
                .filter(|&c| !done[c])
                .max_by(|&a, &b| norm(&resid[a]).total_cmp(&norm(&resid[b]))),
        };
        let Some(c) = next else { break };
        done[c] = true;
        let r = norm(&resid[c]);
        residual[c] = r;
        if r > tol && independent.len() < rows {
            let mut v = std::mem::take(&mut resid[c]);
            // Second pass of Gram-Schmidt against the kept basis ("twice is enough").
            for b in &q {
                project_out(&mut v, b);
            }
            let nv = norm(&v);
            for x in v.iter_mut() {
                *x /= nv;
            }
            for (k, other) in resid.iter_mut().enumerate() {
                if !done[k] {
                    project_out(other, &v);
                }
            }
            q.push(v);
            independent.push(c);
        } else {
            dependent.push(c);
        }
    }
    ColumnSplit {
        independent,
        dependent,
        residual,
    }
}
