//! Kinetic and potential energy, for physics checks (power balance) and simulation logs.

use super::{kinematics, mass_matrix, Data};
use crate::model::{params::idx, Model};
use crate::spatial::Placement;
use nalgebra::Vector3;

/// Absolute placements of every frame in frame 0 for positions `q` (allocates).
pub fn frame_poses(model: &Model, data: &mut Data, q: &[f64]) -> Vec<Placement> {
    data.check(model);
    kinematics::placements(model, data, q);
    let mut poses: Vec<Placement> = Vec::with_capacity(model.dof());
    for (j, joint) in model.joints().iter().enumerate() {
        let x = data.placement[j];
        poses.push(match joint.parent {
            Some(a) => poses[a].compose(&x),
            None => x,
        });
    }
    poses
}

/// `(kinetic, potential)` energy: `T = qd' M(q) qd / 2` (rotor inertias included) and
/// `U = -sum_j g . (M_j p_0j + R_0j MS_j)`.
pub fn energy(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> (f64, f64) {
    let m = mass_matrix(model, data, q);
    let v = nalgebra::DVector::from_column_slice(qd);
    let kinetic = 0.5 * v.dot(&(m * &v));
    let mut potential = 0.0;
    for (j, x) in frame_poses(model, data, q).into_iter().enumerate() {
        let prm = &model.joint(j).params.0;
        let ms = Vector3::new(prm[idx::MX], prm[idx::MY], prm[idx::MZ]);
        potential -= model.gravity.dot(&(x.pos * prm[idx::M] + x.rot * ms));
    }
    (kinetic, potential)
}
