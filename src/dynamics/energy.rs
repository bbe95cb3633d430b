//! Kinetic and potential energy, for physics checks (power balance) and simulation logs.

use super::{kinematics, mass_matrix, Data};
use crate::model::{params::idx, Model};
use nalgebra::{Matrix3, Vector3};

/// Absolute poses `(R_0j, p_0j)` of every frame for positions `q` (allocates).
pub fn frame_poses(model: &Model, data: &mut Data, q: &[f64]) -> Vec<(Matrix3<f64>, Vector3<f64>)> {
    kinematics::placements(model, data, q);
    let mut poses: Vec<(Matrix3<f64>, Vector3<f64>)> = Vec::with_capacity(model.dof());
    for (j, joint) in model.joints().iter().enumerate() {
        let (r, p) = match joint.parent {
            Some(a) => {
                let (ra, pa) = poses[a];
                (ra * data.rot[j], pa + ra * data.pos[j])
            }
            None => (data.rot[j], data.pos[j]),
        };
        poses.push((r, p));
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
    for (j, (r, p)) in frame_poses(model, data, q).into_iter().enumerate() {
        let prm = &model.joint(j).params.0;
        let ms = Vector3::new(prm[idx::MX], prm[idx::MY], prm[idx::MZ]);
        potential -= model.gravity.dot(&(p * prm[idx::M] + r * ms));
    }
    (kinetic, potential)
}
