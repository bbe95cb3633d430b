//! Direct dynamic model `qdd = M(q)^-1 (tau - N(q, qd))` for simulation.

use super::{crba::mass_matrix_at_placements, kinematics, rnea, rnea::rnea_at_placements, Coulomb, Data};
use crate::error::{Error, Result};
use crate::model::Model;

/// `N(q, qd)`: Coriolis, centrifugal, gravity, friction and offset torques.
pub fn nonlinear_effects(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    coulomb: Coulomb,
    out: &mut [f64],
) {
    let zeros = std::mem::take(&mut data.zeros);
    rnea(model, data, q, qd, &zeros, coulomb, out);
    data.zeros = zeros;
}

/// Joint accelerations produced by the torques `tau` (friction with the given Coulomb
/// form). Fails if `M(q)` is not positive definite. Allocates nothing.
pub fn forward_dynamics(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    coulomb: Coulomb,
    qdd: &mut [f64],
) -> Result<()> {
    let n = model.dof();
    assert!(tau.len() == n && qdd.len() == n);
    assert_eq!(q.len(), n);
    kinematics::placements(model, data, q);
    let zeros = std::mem::take(&mut data.zeros);
    rnea_at_placements(model, data, qd, &zeros, coulomb, qdd);
    data.zeros = zeros;
    for j in 0..n {
        qdd[j] = tau[j] - qdd[j];
    }
    mass_matrix_at_placements(model, data);
    cholesky_in_place(&data.mass, &mut data.chol)?;
    cholesky_solve(&data.chol, qdd);
    Ok(())
}

// Hand-written because nalgebra's `Cholesky` consumes its matrix (an allocation per call
// in a 1 kHz loop); this one factors into preallocated storage.
fn cholesky_in_place(a: &nalgebra::DMatrix<f64>, l: &mut nalgebra::DMatrix<f64>) -> Result<()> {
    let n = a.nrows();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        if !(d > 0.0) {
            return Err(Error::numerical(format!(
                "the inertia matrix is not positive definite (pivot {} of joint {}); \
                 check the masses and inertias of the model",
                d,
                j + 1
            )));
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

fn cholesky_solve(l: &nalgebra::DMatrix<f64>, x: &mut [f64]) {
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
