//! The standard regressor of `L` states at once, one state per vector lane: the recursion of
//! [`regressor_into`](super::regressor_into) (paper eq. 2) written on [`F64s`] lanes so that
//! each of its operations is one vector instruction for `L` states (8 with AVX-512, 4 with
//! AVX2). The batch calls run it through [`simd::dispatch`](crate::simd::dispatch).
//!
//! The arithmetic is that of the one-state kernel with two differences of rounding: the
//! placement's rotation is applied as `Rz(q)' (R0' v)` rather than as the product matrix,
//! and `sin_cos` is [`simd::sin_cos`](crate::simd::sin_cos) (within 1 ulp of the standard
//! library's). So the two agree to a few ulps of the regressor's scale, not bit for bit; the
//! lane count and the thread count do not change a bit.

use super::Coulomb;
use crate::model::{params::idx, JointType, Model, N_STD};
use crate::simd::{sin_cos, F64s, V3s};
use nalgebra::Vector3;

/// The constant part of each joint, and the lanes of every intermediate quantity.
pub(super) struct LaneWork<const L: usize> {
    /// Columns of the placement's rotation at `q = 0` (`R0`), and its position.
    r0: Vec<[Vector3<f64>; 3]>,
    p0: Vec<Vector3<f64>>,
    sin: Vec<F64s<L>>,
    cos: Vec<F64s<L>>,
    /// The joint velocities and accelerations of the `L` states.
    qd: Vec<F64s<L>>,
    qdd: Vec<F64s<L>>,
    pos: Vec<V3s<L>>,
    w: Vec<V3s<L>>,
    wd: Vec<V3s<L>>,
    a: Vec<V3s<L>>,
    /// The unit twist of the current joint at each descendant's origin.
    u: Vec<V3s<L>>,
    v: Vec<V3s<L>>,
    /// The regressors of the `L` states, entry after entry (`n x Ns` lanes). Entries that
    /// are zero by the tree's structure are never written, so they stay zero.
    pub(super) lanes: Vec<F64s<L>>,
    /// Room for the `L` regressors state after state, for streamed output whose rows do not
    /// fall on cache lines (allocated only then).
    pub(super) stage: Vec<f64>,
}

impl<const L: usize> LaneWork<L> {
    pub(super) fn new(model: &Model) -> LaneWork<L> {
        let n = model.dof();
        let joints = model.joints();
        let zero = V3s::zero();
        LaneWork {
            r0: joints.iter().map(|j| [0, 1, 2].map(|c| j.placement.rot.column(c).into_owned())).collect(),
            p0: joints.iter().map(|j| j.placement.pos).collect(),
            sin: vec![F64s::splat(0.0); n],
            cos: vec![F64s::splat(1.0); n],
            qd: vec![F64s::splat(0.0); n],
            qdd: vec![F64s::splat(0.0); n],
            pos: vec![zero; n],
            w: vec![zero; n],
            wd: vec![zero; n],
            a: vec![zero; n],
            u: vec![zero; n],
            v: vec![zero; n],
            lanes: vec![F64s::splat(0.0); n * model.n_std()],
            stage: Vec::new(),
        }
    }

    /// `rot_j' x`: for a revolute joint `rot_j = R0 Rz(q)`, so `Rz(q)' (R0' x)`.
    #[inline(always)]
    fn tr_mul(&self, model: &Model, j: usize, x: &V3s<L>) -> V3s<L> {
        let r0 = &self.r0[j];
        let t = V3s { x: x.dot_const(&r0[0]), y: x.dot_const(&r0[1]), z: x.dot_const(&r0[2]) };
        match model.joint(j).kind {
            JointType::Revolute => {
                let (s, c) = (self.sin[j], self.cos[j]);
                V3s { x: c * t.x + s * t.y, y: c * t.y - s * t.x, z: t.z }
            }
            JointType::Prismatic => t,
        }
    }
}

/// `x` as entry `off` of the `L` regressors.
#[inline(always)]
fn put<const L: usize>(lanes: &mut [F64s<L>], off: usize, x: F64s<L>) {
    lanes[off] = x;
}

/// The coefficients of `[XX XY XZ YY YZ ZZ]` in `x' J y` (as `regressor::bilinear`).
#[inline(always)]
fn bilinear<const L: usize>(x: &V3s<L>, y: &V3s<L>) -> [F64s<L>; 6] {
    [x.x * y.x, x.x * y.y + x.y * y.x, x.x * y.z + x.z * y.x, x.y * y.y, x.y * y.z + x.z * y.y, x.z * y.z]
}

/// The 10 inertial coefficients of a link for the unit twist `(u, v)` (see
/// [`regressor`](super::regressor)'s module documentation).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn inertial_row<const L: usize>(stage: &mut [F64s<L>], off: usize, u: &V3s<L>, v: &V3s<L>, w: &V3s<L>, wd: &V3s<L>, a: &V3s<L>) {
    let (b1, b2) = (bilinear(u, wd), bilinear(&u.cross(w), w));
    for k in 0..6 {
        put(stage, off + k, b1[k] + b2[k]);
    }
    let ms = a.cross(u) + v.cross(wd) + v.cross(w).cross(w);
    put(stage, off + idx::MX, ms.x);
    put(stage, off + idx::MY, ms.y);
    put(stage, off + idx::MZ, ms.z);
    put(stage, off + idx::M, v.dot(a));
}

/// [`inertial_row`] for a revolute joint's own link, `u = z`, `v = 0`: the same values with
/// the products by 0 and 1 left out (`u x w = (-w.y, w.x, 0)`, `MS` gets `a x z`).
#[inline(always)]
fn own_row_revolute<const L: usize>(stage: &mut [F64s<L>], off: usize, w: &V3s<L>, wd: &V3s<L>, a: &V3s<L>) {
    let zero = F64s::splat(0.0);
    let nwy = -w.y;
    put(stage, off + idx::XX, nwy * w.x);
    put(stage, off + idx::XY, nwy * w.y + w.x * w.x);
    put(stage, off + idx::XZ, wd.x + nwy * w.z);
    put(stage, off + idx::YY, w.x * w.y);
    put(stage, off + idx::YZ, wd.y + w.x * w.z);
    put(stage, off + idx::ZZ, wd.z);
    put(stage, off + idx::MX, a.y);
    put(stage, off + idx::MY, -a.x);
    put(stage, off + idx::MZ, zero);
    put(stage, off + idx::M, zero);
}

/// The regressors of states `rows` (indices into the row-major `N x n` arrays) into
/// `work.lanes`.
#[inline(always)]
pub(super) fn regressor_lanes<const L: usize>(model: &Model, work: &mut LaneWork<L>, q: &[f64], qd: &[f64], qdd: &[f64], rows: &[usize; L], coulomb: Coulomb) {
    let n = model.dof();
    let ncol = model.n_std();
    let m = n * ncol;
    debug_assert_eq!(work.lanes.len(), m);
    // Forward: placements, then velocities and accelerations (kinematics.rs).
    for j in 0..n {
        let joint = model.joint(j);
        let qj = F64s::gather(q, rows, n, j);
        let (qdj, qddj) = (F64s::gather(qd, rows, n, j), F64s::gather(qdd, rows, n, j));
        (work.qd[j], work.qdd[j]) = (qdj, qddj);
        match joint.kind {
            JointType::Revolute => {
                (work.sin[j], work.cos[j]) = sin_cos(qj);
                work.pos[j] = V3s::splat(&work.p0[j]);
            }
            JointType::Prismatic => work.pos[j] = V3s::splat(&work.p0[j]) + V3s::splat(&work.r0[j][2]).scale(qj),
        }
        let (w_in, wd_in, a_in) = match joint.parent {
            Some(p) => {
                let pj = work.pos[j];
                let (w, wd) = (work.w[p], work.wd[p]);
                let a_p = work.a[p] + wd.cross(&pj) + w.cross(&w.cross(&pj));
                (work.tr_mul(model, j, &w), work.tr_mul(model, j, &wd), work.tr_mul(model, j, &a_p))
            }
            None => (V3s::zero(), V3s::zero(), work.tr_mul(model, j, &V3s::splat(&-model.gravity))),
        };
        match joint.kind {
            JointType::Revolute => {
                work.w[j] = V3s { z: w_in.z + qdj, ..w_in };
                work.wd[j] = V3s { x: wd_in.x + w_in.y * qdj, y: wd_in.y - w_in.x * qdj, z: wd_in.z + qddj };
                work.a[j] = a_in;
            }
            JointType::Prismatic => {
                work.w[j] = w_in;
                work.wd[j] = wd_in;
                // a = R'(...) + qdd z + 2 w x (qd z), with w x z = (w.y, -w.x, 0).
                let two_qd = qdj * F64s::splat(2.0);
                work.a[j] = V3s { x: a_in.x + w_in.y * two_qd, y: a_in.y - w_in.x * two_qd, z: a_in.z + qddj };
            }
        }
    }
    // Backward: each joint's unit twist carried down its subtree.
    let (zero, one, z) = (V3s::<L>::zero(), F64s::<L>::splat(1.0), V3s::<L>::splat(&Vector3::z()));
    for i in 0..n {
        let row = i * ncol;
        let (u, v) = match model.joint(i).kind {
            JointType::Revolute => (z, zero),
            JointType::Prismatic => (zero, z),
        };
        work.u[i] = u;
        work.v[i] = v;
        let stage = &mut work.lanes;
        match model.joint(i).kind {
            JointType::Revolute => own_row_revolute(stage, row + N_STD * i, &work.w[i], &work.wd[i], &work.a[i]),
            JointType::Prismatic => inertial_row(stage, row + N_STD * i, &u, &v, &work.w[i], &work.wd[i], &work.a[i]),
        }
        let (qdi, qddi) = (work.qd[i], work.qdd[i]);
        put(stage, row + N_STD * i + idx::IA, qddi);
        put(stage, row + N_STD * i + idx::FV, qdi);
        put(stage, row + N_STD * i + idx::FC, coulomb.eval_lanes(qdi));
        put(stage, row + N_STD * i + idx::OFF, one);
        for &j in model.descendants(i) {
            let p = model.joint(j).parent.expect("a descendant has a parent");
            let (up, vp) = (work.u[p], work.v[p]);
            let uj = work.tr_mul(model, j, &up);
            let vj = work.tr_mul(model, j, &(vp + up.cross(&work.pos[j])));
            work.u[j] = uj;
            work.v[j] = vj;
            inertial_row(&mut work.lanes, row + N_STD * j, &uj, &vj, &work.w[j], &work.wd[j], &work.a[j]);
        }
    }
    // Coupled motors' Iam, Fvm, Fcm after the joints' columns (scalar: a few entries).
    for (k, motor) in model.coupled_motors().iter().enumerate() {
        let col = N_STD * n + 3 * k;
        let speeds = rows.map(|s| (motor.velocity(&qd[s * n..(s + 1) * n]), motor.velocity(&qdd[s * n..(s + 1) * n])));
        let (v, vd) = (F64s(speeds.map(|x| x.0)), F64s(speeds.map(|x| x.1)));
        let cv = coulomb.eval_lanes(v);
        for (j, c) in &motor.coefficients {
            let e = j * ncol + col;
            work.lanes[e] = vd * *c;
            work.lanes[e + 1] = v * *c;
            work.lanes[e + 2] = cv * *c;
        }
    }
}
