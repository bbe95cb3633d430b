//! The directional derivative of the standard regressor (paper eq. 2),
//! `dW = d/de IDM_st(q + e dq, qd + e dqd, qdd + e dqdd)` at `e = 0`: the tangent-linear
//! form of [`regressor_into`](super::regressor_into), written out by hand.
//!
//! Why by hand: the recursion is 60 lines of 3-vector algebra, and a dual-number type would
//! have to be threaded through `spatial`, `kinematics` and `Data` (every kernel) for this one
//! user (the exciting-trajectory design, whose gradient is `sum_s <dcrit/dW_s, dW_s>`).
//! Each line below is the product rule applied to the matching line of the forward pass:
//! - placement: `R = R0 Rz(q)` gives `dR = R [z]x dq` (revolute), `dp = R z dq` (prismatic);
//! - motion: `w = R' w_p + qd z` gives `dw = dR' w_p + R' dw_p + dqd z`, and so on;
//! - rows: the bilinear coefficients of `J`, `MS`, `M` differentiated in each factor.
//!
//! `tests/suite/excite.rs` checks it against central differences of the regressor on random
//! chains and trees with revolute and prismatic joints and coupled motors.

use super::regressor::bilinear;
use super::{kinematics, Coulomb, Data};
use crate::model::{params::idx, JointType, Model, N_STD};
use crate::spatial::Twist;
use nalgebra::{Matrix3, Vector3};

/// Scratch space of the tangent pass (one per model; allocation-free afterwards).
#[derive(Debug, Clone)]
pub struct TangentData {
    rot: Vec<Matrix3<f64>>,
    pos: Vec<Vector3<f64>>,
    w: Vec<Vector3<f64>>,
    wd: Vec<Vector3<f64>>,
    a: Vec<Vector3<f64>>,
    twist: Vec<Twist>,
    dtwist: Vec<Twist>,
    /// Links whose motion the direction changes (a joint with a non-zero component, or a
    /// descendant of one): outside them the tangent is zero and is not computed.
    active: Vec<bool>,
}

impl TangentData {
    pub fn new(model: &Model) -> TangentData {
        let n = model.dof();
        let z = Vector3::zeros();
        let t = Twist { ang: z, lin: z };
        TangentData {
            rot: vec![Matrix3::zeros(); n],
            pos: vec![z; n],
            w: vec![z; n],
            wd: vec![z; n],
            a: vec![z; n],
            twist: vec![t; n],
            dtwist: vec![t; n],
            active: vec![true; n],
        }
    }
}

/// A quantity and its tangent.
#[derive(Clone, Copy)]
struct D3 {
    v: Vector3<f64>,
    d: Vector3<f64>,
}

/// Link `j`'s `w, wd, a` with their tangents.
#[inline(always)]
fn link_motion(data: &Data, tan: &TangentData, j: usize) -> [D3; 3] {
    [D3 { v: data.w[j], d: tan.w[j] }, D3 { v: data.wd[j], d: tan.wd[j] }, D3 { v: data.a[j], d: tan.a[j] }]
}

/// Tangent of the 10 inertial coefficients of a link for the unit twist `t` with tangent `dt`
/// (see `regressor::inertial_row`).
#[inline(always)]
fn inertial_row_tangent(out: &mut [f64], t: &Twist, dt: &Twist, [w, wd, a]: [D3; 3]) {
    let u = D3 { v: t.ang, d: dt.ang };
    let v = D3 { v: t.lin, d: dt.lin };
    let b1 = bilinear(&u.d, &wd.v);
    let b1b = bilinear(&u.v, &wd.d);
    let e = u.v.cross(&w.v);
    let de = u.d.cross(&w.v) + u.v.cross(&w.d);
    let b2 = bilinear(&de, &w.v);
    let b2b = bilinear(&e, &w.d);
    for k in 0..6 {
        out[k] = b1[k] + b1b[k] + b2[k] + b2b[k];
    }
    let vw = v.v.cross(&w.v);
    let dvw = v.d.cross(&w.v) + v.v.cross(&w.d);
    let dms = a.d.cross(&u.v) + a.v.cross(&u.d) + v.d.cross(&wd.v) + v.v.cross(&wd.d) + dvw.cross(&w.v) + vw.cross(&w.d);
    out[idx::MX] = dms.x;
    out[idx::MY] = dms.y;
    out[idx::MZ] = dms.z;
    out[idx::M] = v.d.dot(&a.v) + v.v.dot(&a.d);
}

/// The directional derivative of the standard regressor at `(q, qd, qdd)` along
/// `(dq, dqd, dqdd)`, into `out` (row-major `n x Ns`, as [`regressor_into`](super::regressor_into)).
/// Allocates nothing.
///
/// # Panics
/// When a slice's length does not fit the model.
pub fn regressor_tangent_into(
    model: &Model,
    data: &mut Data,
    tan: &mut TangentData,
    state: [&[f64]; 3],
    direction: [&[f64]; 3],
    coulomb: Coulomb,
    out: &mut [f64],
) {
    prepare_tangent(model, data, state);
    regressor_tangent_prepared(model, data, tan, state[1], direction, coulomb, out);
}

/// The forward pass at `(q, qd, qdd)` that [`regressor_tangent_prepared`] differentiates:
/// several directions at one state share it.
pub fn prepare_tangent(model: &Model, data: &mut Data, [q, qd, qdd]: [&[f64]; 3]) {
    let n = model.dof();
    assert!(q.len() == n && qd.len() == n && qdd.len() == n);
    data.check(model);
    kinematics::placements(model, data, q);
    kinematics::motion(model, data, qd, qdd, &model.gravity);
}

/// [`regressor_tangent_into`] at the state of the last [`prepare_tangent`] call on `data`
/// (with the same `qd`): the tangent of the placements, of the forward motion recursion, then
/// of each row's backward sweep, and the coupled motors' columns.
pub fn regressor_tangent_prepared(
    model: &Model,
    data: &Data,
    tan: &mut TangentData,
    qd: &[f64],
    direction: [&[f64]; 3],
    coulomb: Coulomb,
    out: &mut [f64],
) {
    let [dq, dqd, dqdd] = direction;
    let n = model.dof();
    assert!(qd.len() == n && dq.len() == n && dqd.len() == n && dqdd.len() == n);
    assert!(out.len() == n * model.n_std() && tan.w.len() == n);
    for (j, joint) in model.joints().iter().enumerate() {
        let own = dq[j] != 0.0 || dqd[j] != 0.0 || dqdd[j] != 0.0;
        tan.active[j] = own || joint.parent.is_some_and(|p| tan.active[p]);
    }
    placements_tangent(model, data, tan, dq);
    motion_tangent(model, data, tan, qd, dqd, dqdd);
    out.fill(0.0);
    rows_tangent(model, data, tan, qd, dqd, dqdd, coulomb, out);
    coupled_motors_tangent(model, qd, dqd, dqdd, coulomb, out);
}

/// The tangent of each joint's placement in its parent along `dq`.
fn placements_tangent(model: &Model, data: &Data, tan: &mut TangentData, dq: &[f64]) {
    for (j, joint) in model.joints().iter().enumerate() {
        let r = &data.placement[j].rot;
        match joint.kind {
            JointType::Revolute => {
                let c0 = r.column(0).into_owned();
                let c1 = r.column(1).into_owned();
                tan.rot[j] = Matrix3::from_columns(&[c1 * dq[j], -c0 * dq[j], Vector3::zeros()]);
                tan.pos[j] = Vector3::zeros();
            }
            JointType::Prismatic => {
                tan.rot[j] = Matrix3::zeros();
                tan.pos[j] = r.column(2) * dq[j];
            }
        }
    }
}

/// The parent's `(w, dw, wd, dwd, a, da)` seen at joint `j`'s origin (the base: at rest under
/// gravity, with no tangent).
fn parent_motion(model: &Model, data: &Data, tan: &TangentData, j: usize) -> [Vector3<f64>; 6] {
    let (pj, dpj) = (data.placement[j].pos, tan.pos[j]);
    match model.joint(j).parent {
        Some(p) => {
            let (w, wd, dw, dwd) = (data.w[p], data.wd[p], tan.w[p], tan.wd[p]);
            let a = data.a[p] + wd.cross(&pj) + w.cross(&w.cross(&pj));
            let da = tan.a[p] + dwd.cross(&pj) + wd.cross(&dpj) + dw.cross(&w.cross(&pj)) + w.cross(&(dw.cross(&pj) + w.cross(&dpj)));
            [w, dw, wd, dwd, a, da]
        }
        None => {
            let z3 = Vector3::zeros();
            [z3, z3, z3, z3, -model.gravity, z3]
        }
    }
}

/// The tangent of the forward motion recursion (`kinematics::motion`): `dw`, `dwd`, `da` of
/// every moved link (zero for the others).
fn motion_tangent(model: &Model, data: &Data, tan: &mut TangentData, qd: &[f64], dqd: &[f64], dqdd: &[f64]) {
    let z = Vector3::z();
    for (j, joint) in model.joints().iter().enumerate() {
        if !tan.active[j] {
            let z3 = Vector3::zeros();
            (tan.w[j], tan.wd[j], tan.a[j]) = (z3, z3, z3);
            continue;
        }
        let (rot, drot) = (&data.placement[j].rot, &tan.rot[j]);
        let [w_p, dw_p, wd_p, dwd_p, a_p, da_p] = parent_motion(model, data, tan, j);
        let w_in = rot.tr_mul(&w_p);
        let dw_in = drot.tr_mul(&w_p) + rot.tr_mul(&dw_p);
        let dwd_in = drot.tr_mul(&wd_p) + rot.tr_mul(&dwd_p);
        let da_in = drot.tr_mul(&a_p) + rot.tr_mul(&da_p);
        match joint.kind {
            JointType::Revolute => {
                tan.w[j] = dw_in + z * dqd[j];
                tan.wd[j] = Vector3::new(
                    dwd_in.x + dw_in.y * qd[j] + w_in.y * dqd[j],
                    dwd_in.y - dw_in.x * qd[j] - w_in.x * dqd[j],
                    dwd_in.z + dqdd[j],
                );
                tan.a[j] = da_in;
            }
            JointType::Prismatic => {
                tan.w[j] = dw_in;
                tan.wd[j] = dwd_in;
                tan.a[j] = da_in + z * dqdd[j] + w_in.cross(&z) * (2.0 * dqd[j]) + dw_in.cross(&z) * (2.0 * qd[j]);
            }
        }
    }
}

/// Every row's tangent: joint `i`'s axis carried out to each descendant (the backward sweep's
/// twists and their tangents), the inertial columns of the moved links, and the drive terms.
#[allow(clippy::too_many_arguments)]
fn rows_tangent(model: &Model, data: &Data, tan: &mut TangentData, qd: &[f64], dqd: &[f64], dqdd: &[f64], coulomb: Coulomb, out: &mut [f64]) {
    let (z, ncol) = (Vector3::z(), model.n_std());
    let still = Twist { ang: Vector3::zeros(), lin: Vector3::zeros() };
    for i in 0..model.dof() {
        let row = &mut out[i * ncol..(i + 1) * ncol];
        let t = match model.joint(i).kind {
            JointType::Revolute => Twist { ang: z, lin: Vector3::zeros() },
            JointType::Prismatic => Twist { ang: Vector3::zeros(), lin: z },
        };
        tan.twist[i] = t;
        tan.dtwist[i] = still;
        if tan.active[i] {
            inertial_row_tangent(&mut row[N_STD * i..N_STD * i + 10], &t, &still, link_motion(data, tan, i));
        }
        row[N_STD * i + idx::IA] = dqdd[i];
        row[N_STD * i + idx::FV] = dqd[i];
        row[N_STD * i + idx::FC] = coulomb.slope(qd[i]) * dqd[i];
        for &j in model.descendants(i) {
            let p = model.joint(j).parent.expect("a descendant has a parent");
            let x = &data.placement[j];
            let (tp, dtp) = (tan.twist[p], tan.dtwist[p]);
            let lever = tp.lin + tp.ang.cross(&x.pos);
            let tj = Twist { ang: x.rot.tr_mul(&tp.ang), lin: x.rot.tr_mul(&lever) };
            tan.twist[j] = tj;
            if !tan.active[j] {
                tan.dtwist[j] = still;
                continue;
            }
            let dlever = dtp.lin + dtp.ang.cross(&x.pos) + tp.ang.cross(&tan.pos[j]);
            let dtj = Twist {
                ang: tan.rot[j].tr_mul(&tp.ang) + x.rot.tr_mul(&dtp.ang),
                lin: tan.rot[j].tr_mul(&lever) + x.rot.tr_mul(&dlever),
            };
            tan.dtwist[j] = dtj;
            inertial_row_tangent(&mut row[N_STD * j..N_STD * j + 10], &tj, &dtj, link_motion(data, tan, j));
        }
    }
}

/// The coupled motors' columns (rotor inertia, viscous and Coulomb friction of each motor
/// velocity `v = sum c_j qd_j`) along the direction.
fn coupled_motors_tangent(model: &Model, qd: &[f64], dqd: &[f64], dqdd: &[f64], coulomb: Coulomb, out: &mut [f64]) {
    let (n, ncol) = (model.dof(), model.n_std());
    for (k, m) in model.coupled_motors().iter().enumerate() {
        let (v, dv, dvd) = (m.velocity(qd), m.velocity(dqd), m.velocity(dqdd));
        let col = N_STD * n + 3 * k;
        for (j, c) in &m.coefficients {
            let row = &mut out[j * ncol..(j + 1) * ncol];
            row[col] = c * dvd;
            row[col + 1] = c * dv;
            row[col + 2] = c * coulomb.slope(v) * dv;
        }
    }
}
