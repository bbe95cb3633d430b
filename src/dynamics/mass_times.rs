//! The product `M(q) v` of the joint-space inertia matrix ([GJJ] eq. 1) with a vector, by
//! the Newton-Euler recursion at zero velocity and without gravity ([KD] ch. 9): the
//! torques that the accelerations `v` need from rest. It is what computed-torque control's
//! feedback term `M_hat(q_r) (Kp e + Kv e_dot)` uses, at about half the cost of forming `M`
//! by the CRBA and multiplying.

use super::{kinematics, Data};
use crate::model::{params::idx, JointType, Model};
use crate::spatial::Wrench;
use nalgebra::Vector3;

/// `M(q) v` into `out` (rotor inertias and coupled motors' `Iam` included, as in
/// [`mass_matrix`](super::mass_matrix)). Allocates nothing.
///
/// # Panics
/// When a slice's length is not the model's joint count.
pub fn mass_times(model: &Model, data: &mut Data, q: &[f64], v: &[f64], out: &mut [f64]) {
    let n = model.dof();
    assert!(q.len() == n && v.len() == n && out.len() == n, "mass_times: slice lengths do not fit the model");
    data.check(model);
    kinematics::placements(model, data, q);
    let z = Vector3::z();
    // Forward: angular and linear accelerations of every link from rest (no velocity
    // products, no gravity), and the wrench each needs at its origin.
    for (j, joint) in model.joints().iter().enumerate() {
        let x = &data.placement[j];
        let (wd_in, a_in) = match joint.parent {
            Some(p) => {
                let wd = data.wd[p];
                (x.rot.tr_mul(&wd), x.rot.tr_mul(&(data.a[p] + wd.cross(&x.pos))))
            }
            None => (Vector3::zeros(), Vector3::zeros()),
        };
        let (wd, a) = match joint.kind {
            JointType::Revolute => (wd_in + z * v[j], a_in),
            JointType::Prismatic => (wd_in, a_in + z * v[j]),
        };
        data.wd[j] = wd;
        data.a[j] = a;
        let p = &joint.params.0;
        let ms = Vector3::new(p[idx::MX], p[idx::MY], p[idx::MZ]);
        let jt = super::rnea::inertia_tensor(p);
        data.wrench[j] = Wrench { force: a * p[idx::M] + wd.cross(&ms), moment: jt * wd + ms.cross(&a) };
    }
    // Backward: each subtree's wrench into its antecedent, the joint's component out.
    for j in (0..n).rev() {
        let joint = model.joint(j);
        let wr = data.wrench[j];
        out[j] = match joint.kind {
            JointType::Revolute => wr.moment.z,
            JointType::Prismatic => wr.force.z,
        } + joint.params.0[idx::IA] * v[j];
        if let Some(a) = joint.parent {
            let moved = data.placement[j].act_wrench(&wr);
            data.wrench[a] += moved;
        }
    }
    for m in model.coupled_motors() {
        let f = m.drive.ia * m.velocity(v);
        for (j, c) in &m.coefficients {
            out[*j] += c * f;
        }
    }
}
