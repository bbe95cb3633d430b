//! The inverse dynamic model `tau = IDM(q, qd, qdd)` ([GJJ] eq. 1) by Newton-Euler
//! ([KD] ch. 9).

use super::{kinematics, Coulomb, Data};
use crate::model::{params::idx, JointType, Model};
use crate::spatial::Wrench;
use nalgebra::{Matrix3, Vector3};

/// Inertia tensor of a link at its frame origin.
#[inline]
pub(crate) fn inertia_tensor(p: &[f64; 14]) -> Matrix3<f64> {
    Matrix3::new(
        p[idx::XX], p[idx::XY], p[idx::XZ],
        p[idx::XY], p[idx::YY], p[idx::YZ],
        p[idx::XZ], p[idx::YZ], p[idx::ZZ],
    )
}

/// Joint torques (forces for prismatic joints) into `tau`:
/// `tau = M(q) qdd + N(q, qd)`, including `Ia qdd + Fv qd + Fc c(qd) + OFF` per joint,
/// with the Coulomb form `c` given by `coulomb`. Allocates nothing.
///
/// # Panics
/// When a slice's length is not the model's joint count.
pub fn rnea(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64], coulomb: Coulomb, tau: &mut [f64]) {
    let n = model.dof();
    assert!(q.len() == n && qd.len() == n && qdd.len() == n && tau.len() == n);
    data.check(model);
    kinematics::placements(model, data, q);
    rnea_at_placements(model, data, qd, qdd, coulomb, tau);
}

/// RNEA on the placements already in `data` (shared with forward dynamics).
pub(crate) fn rnea_at_placements(model: &Model, data: &mut Data, qd: &[f64], qdd: &[f64], coulomb: Coulomb, tau: &mut [f64]) {
    let n = model.dof();
    kinematics::motion(model, data, qd, qdd, &model.gravity);
    coulomb.eval_into(qd, &mut data.coulomb);
    // Link wrenches at the origin of each frame (Khalil's F_j, N_j).
    for (j, joint) in model.joints().iter().enumerate() {
        let p = &joint.params.0;
        let ms = Vector3::new(p[idx::MX], p[idx::MY], p[idx::MZ]);
        let (w, wd, a) = (data.w[j], data.wd[j], data.a[j]);
        let jt = inertia_tensor(p);
        data.wrench[j] = Wrench {
            force: a * p[idx::M] + wd.cross(&ms) + w.cross(&w.cross(&ms)),
            moment: jt * wd + w.cross(&(jt * w)) + ms.cross(&a),
        };
    }
    // Backward recursion: accumulate each subtree's wrench into its antecedent.
    for j in (0..n).rev() {
        let joint = model.joint(j);
        let p = &joint.params.0;
        let wr = data.wrench[j];
        tau[j] = match joint.kind {
            JointType::Revolute => wr.moment.z,
            JointType::Prismatic => wr.force.z,
        } + p[idx::IA] * qdd[j]
            + p[idx::FV] * qd[j]
            + p[idx::FC] * data.coulomb[j]
            + p[idx::OFF];
        if let Some(a) = joint.parent {
            let moved = data.placement[j].act_wrench(&wr);
            data.wrench[a] += moved;
        }
    }
    add_motor_torques(model, qd, qdd, coulomb, tau);
}

/// The drive terms of coupled motors: `c_j (Iam vd_m + Fvm v_m + Fcm c(v_m))` on each joint
/// the motor turns with (see [`Transmission`](crate::model::Transmission)).
#[inline]
fn add_motor_torques(model: &Model, qd: &[f64], qdd: &[f64], coulomb: Coulomb, tau: &mut [f64]) {
    for m in model.coupled_motors() {
        let (v, vd) = (m.velocity(qd), m.velocity(qdd));
        let f = m.drive.ia * vd + m.drive.fv * v + m.drive.fc * coulomb.eval(v);
        for (j, c) in &m.coefficients {
            tau[*j] += c * f;
        }
    }
}

/// Gravity torques `g(q)`: the IDM at rest without friction or offset.
pub fn gravity_torque(model: &Model, data: &mut Data, q: &[f64], tau: &mut [f64]) {
    let n = model.dof();
    let zeros = std::mem::take(&mut data.zeros);
    rnea(model, data, q, &zeros, &zeros, Coulomb::Sign, tau);
    data.zeros = zeros;
    for (j, t) in tau.iter_mut().enumerate().take(n) {
        *t -= model.joint(j).params.0[idx::OFF];
    }
}
