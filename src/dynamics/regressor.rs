//! The standard regressor `IDM_st(q, qd, qdd)` (paper eq. 2): the `n x 14n` Jacobian of the
//! joint torques with respect to the standard parameters, computed numerically.
//!
//! The torque of joint `i` is the power pairing of its unit twist with the inertial wrench
//! of every link `j` of its subtree. Expressing the twist `(u, v)` of joint `i` at the
//! origin of link `j`, in frame `j`, the wrench `F = M a + wd x MS + w x (w x MS)`,
//! `N = J wd + w x (J w) + MS x a` gives for link `j`'s parameters the coefficients
//! - `J`  : `b(u, wd) + b(u x w, w)`, with `b(x, y)` the symmetric bilinear form of `J`;
//! - `MS` : `a x u + v x wd + (v x w) x w`;
//! - `M`  : `v . a`.
//!
//! so one forward pass plus one twist transport per (joint, descendant) pair suffices.

use super::{kinematics, Coulomb, Data};
use crate::model::{params::idx, JointType, Model, N_STD};
use crate::spatial::Twist;
use nalgebra::{DMatrix, Vector3};

/// Coefficients of `[XX XY XZ YY YZ ZZ]` in `x' J y` for the symmetric tensor `J`.
#[inline(always)]
pub(super) fn bilinear(x: &Vector3<f64>, y: &Vector3<f64>) -> [f64; 6] {
    [
        x.x * y.x,
        x.x * y.y + x.y * y.x,
        x.x * y.z + x.z * y.x,
        x.y * y.y,
        x.y * y.z + x.z * y.y,
        x.z * y.z,
    ]
}

/// Write the 10 inertial coefficients of link `j` for the unit twist `t = (u, v)`.
#[inline(always)]
fn inertial_row(out: &mut [f64], t: &Twist, w: &Vector3<f64>, wd: &Vector3<f64>, a: &Vector3<f64>) {
    let (u, v) = (&t.ang, &t.lin);
    let b1 = bilinear(u, wd);
    let b2 = bilinear(&u.cross(w), w);
    for k in 0..6 {
        out[k] = b1[k] + b2[k];
    }
    let ms = a.cross(u) + v.cross(wd) + v.cross(w).cross(w);
    out[idx::MX] = ms.x;
    out[idx::MY] = ms.y;
    out[idx::MZ] = ms.z;
    out[idx::M] = v.dot(a);
}

/// Standard regressor into `out`, row-major `n x Ns` (`out[i * Ns + 14 j + k]` is the
/// coefficient of parameter `k` of joint `j` in the torque of joint `i`; coupled motors'
/// `Iam, Fvm, Fcm` follow the `14 n` joint columns, see [`Model::n_std`]). The Coulomb
/// column uses `coulomb`. Allocates nothing.
///
/// # Panics
/// When a slice's length does not fit the model.
pub fn regressor_into(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    coulomb: Coulomb,
    out: &mut [f64],
) {
    let n = model.dof();
    let ncol = model.n_std();
    assert!(q.len() == n && qd.len() == n && qdd.len() == n && out.len() == n * ncol);
    data.check(model);
    kinematics::placements(model, data, q);
    kinematics::motion(model, data, qd, qdd, &model.gravity);
    coulomb.eval_into(qd, &mut data.coulomb);
    out.fill(0.0);
    let z = Vector3::z();
    for i in 0..n {
        let row = &mut out[i * ncol..(i + 1) * ncol];
        // Twist of joint i at its own origin.
        let t = match model.joint(i).kind {
            JointType::Revolute => Twist { ang: z, lin: Vector3::zeros() },
            JointType::Prismatic => Twist { ang: Vector3::zeros(), lin: z },
        };
        data.twist[i] = t;
        inertial_row(&mut row[N_STD * i..N_STD * i + 10], &t, &data.w[i], &data.wd[i], &data.a[i]);
        row[N_STD * i + idx::IA] = qdd[i];
        row[N_STD * i + idx::FV] = qd[i];
        row[N_STD * i + idx::FC] = data.coulomb[i];
        row[N_STD * i + idx::OFF] = 1.0;
        for &j in model.descendants(i) {
            let p = model.joint(j).parent.expect("a descendant has a parent");
            let tj = data.placement[j].inv_act_twist(&data.twist[p]);
            data.twist[j] = tj;
            inertial_row(&mut row[N_STD * j..N_STD * j + 10], &tj, &data.w[j], &data.wd[j], &data.a[j]);
        }
    }
    // Coupled motors' Iam, Fvm, Fcm after the joints' columns.
    for (k, m) in model.coupled_motors().iter().enumerate() {
        let (v, vd) = (m.velocity(qd), m.velocity(qdd));
        let col = N_STD * n + 3 * k;
        for (j, c) in &m.coefficients {
            let row = &mut out[j * ncol..(j + 1) * ncol];
            row[col] = c * vd;
            row[col + 1] = c * v;
            row[col + 2] = c * coulomb.eval(v);
        }
    }
}

/// Standard regressor as an `n x 14n` matrix (allocates; for offline use).
pub fn regressor(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    coulomb: Coulomb,
) -> DMatrix<f64> {
    let n = model.dof();
    let mut buf = vec![0.0; n * model.n_std()];
    regressor_into(model, data, q, qd, qdd, coulomb, &mut buf);
    DMatrix::from_row_slice(n, model.n_std(), &buf)
}
