//! Direct dynamic model `qdd = M(q)^-1 (tau - N(q, qd))` for simulation.

use super::{crba::mass_matrix_at_placements, kinematics, rnea, rnea::rnea_at_placements, Coulomb, Data};
use crate::error::{Error, Result};
use crate::linalg::{cholesky_in_place, cholesky_solve, LinalgError};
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
///
/// # Panics
/// When a slice's length is not the model's joint count.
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
    data.check(model);
    kinematics::placements(model, data, q);
    let zeros = std::mem::take(&mut data.zeros);
    rnea_at_placements(model, data, qd, &zeros, coulomb, qdd);
    data.zeros = zeros;
    for j in 0..n {
        qdd[j] = tau[j] - qdd[j];
    }
    mass_matrix_at_placements(model, data);
    cholesky_in_place(&data.mass, &mut data.chol).map_err(|e| match e {
        LinalgError::NotPositive { index, pivot } => Error::numerical(format!(
            "the inertia matrix is not positive definite (pivot {pivot} of joint {}); check the masses and inertias of the model",
            index + 1
        )),
        other => Error::numerical(format!("the inertia matrix: {other}")),
    })?;
    cholesky_solve(&data.chol, qdd);
    Ok(())
}

