//! Forward recursion of the Newton-Euler algorithm: placements, velocities and
//! accelerations of every link in its own frame ([KD] ch. 9).

use super::Data;
use crate::model::{JointType, Model};
use crate::simd;
use nalgebra::Vector3;

/// Update `placement[j]` (frame j in its antecedent's frame) for positions `q`.
///
/// The sines and cosines of all joints come from [`simd::sin_cos_slice`] (four lanes at a
/// time, within 1 ulp of libm's): six scalar `sincos` calls were a fifth of the mass matrix
/// on the TX40 (`perf`, NOTES.md issue 15).
#[inline]
pub(crate) fn placements(model: &Model, data: &mut Data, q: &[f64]) {
    simd::sin_cos_slice(q, &mut data.sin, &mut data.cos);
    for (j, joint) in model.joints().iter().enumerate() {
        let x0 = &joint.placement;
        let x = &mut data.placement[j];
        match joint.kind {
            JointType::Revolute => {
                // rot = R0 * Rz(q): only the first two columns change.
                let (s, c) = (data.sin[j], data.cos[j]);
                let c0 = x0.rot.column(0);
                let c1 = x0.rot.column(1);
                x.rot.set_column(0, &(c0 * c + c1 * s));
                x.rot.set_column(1, &(c1 * c - c0 * s));
                x.rot.set_column(2, &x0.rot.column(2));
                x.pos = x0.pos;
            }
            JointType::Prismatic => {
                x.rot = x0.rot;
                x.pos = x0.pos + x0.rot.column(2) * q[j];
            }
        }
    }
}

/// Velocities and accelerations of all links; gravity enters as the base acceleration
/// `-g`, so `a[j]` is the acceleration of origin j minus gravity, in frame j.
#[inline]
pub(crate) fn motion(model: &Model, data: &mut Data, qd: &[f64], qdd: &[f64], gravity: &Vector3<f64>) {
    let z = Vector3::z();
    for (j, joint) in model.joints().iter().enumerate() {
        let x = &data.placement[j];
        let (w_p, wd_p, a_p) = match joint.parent {
            Some(p) => {
                let pj = x.pos;
                let (w, wd) = (data.w[p], data.wd[p]);
                (w, wd, data.a[p] + wd.cross(&pj) + w.cross(&w.cross(&pj)))
            }
            None => (Vector3::zeros(), Vector3::zeros(), -gravity),
        };
        let rot = &x.rot;
        let w_in = rot.tr_mul(&w_p);
        let a_in = rot.tr_mul(&a_p);
        match joint.kind {
            JointType::Revolute => {
                let wd_in = rot.tr_mul(&wd_p);
                data.w[j] = Vector3::new(w_in.x, w_in.y, w_in.z + qd[j]);
                // wd = R' wd_p + qdd z + (R' w_p) x (qd z)
                data.wd[j] = Vector3::new(wd_in.x + w_in.y * qd[j], wd_in.y - w_in.x * qd[j], wd_in.z + qdd[j]);
                data.a[j] = a_in;
            }
            JointType::Prismatic => {
                data.w[j] = w_in;
                data.wd[j] = rot.tr_mul(&wd_p);
                // a = R'(...) + qdd z + 2 w x (qd z)
                data.a[j] = a_in + z * qdd[j] + w_in.cross(&z) * (2.0 * qd[j]);
            }
        }
    }
}
