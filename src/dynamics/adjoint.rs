//! The adjoint (reverse mode) of the standard regressor (paper eq. 2): for weights `G` of the
//! regressor's entries, the gradient of `L = sum_ic G_ic W_ic(q, qd, qdd)` with respect to
//! `q`, `qd` and `qdd` in one backward pass, where the tangent
//! ([`regressor_tangent_prepared`](super::regressor_tangent_prepared)) needs one pass per
//! direction (`3n` for the gradient).
//!
//! Its users are the exciting-trajectory design, whose criterion's gradient is
//! `sum_s <dcrit/dW_s, dW_s>`, and the torque constraints' Jacobian, since
//! `sum_i lambda_i tau_i = sum_ic (lambda_i chi_c) W_ic`.
//!
//! Written by hand for the reason the tangent is: each step below is the transpose of one
//! line of the forward pass, in reverse order.
//! - rows: with `J_g`, `m_g`, `M_g` the weights of link `j`'s `J`, `MS`, `M` coefficients for
//!   the unit twist `(u, v)` of joint `i` (see `regressor::inertial_row`),
//!   `dL/du = J_g wd + w x J_g w + m_g x a`, `dL/dv = wd x m_g + w x (w x m_g) + M_g a`,
//!   and the link's `w`, `wd`, `a` collect their adjoints over every `i`;
//! - twist transport `t_j = X_j^-1 t_p`: `y = R' x` gives `x_bar = R y_bar`, and
//!   `dy/dq_j = y x z` for a revolute joint (`R = R0 Rz(q)`);
//! - motion recursion: the same two rules through `w = R' w_p + qd z`, ..., from the tip to
//!   the base.
//!
//! `tests/suite/excite.rs` checks it against central differences on random chains and
//! trees with revolute and prismatic joints and coupled motors, and against the tangent.

use super::{Coulomb, Data};
use crate::model::{params::idx, JointType, Model, N_STD};
use crate::spatial::Twist;
use nalgebra::{Matrix3, Vector3};

/// Scratch space of the adjoint pass (one per model; allocation-free afterwards).
#[derive(Debug, Clone)]
pub struct AdjointData {
    twist: Vec<Twist>,
    bar_twist: Vec<Twist>,
    bar_w: Vec<Vector3<f64>>,
    bar_wd: Vec<Vector3<f64>>,
    bar_a: Vec<Vector3<f64>>,
}

impl AdjointData {
    pub fn new(model: &Model) -> AdjointData {
        let n = model.dof();
        let z = Vector3::zeros();
        let t = Twist { ang: z, lin: z };
        AdjointData { twist: vec![t; n], bar_twist: vec![t; n], bar_w: vec![z; n], bar_wd: vec![z; n], bar_a: vec![z; n] }
    }
}

/// The symmetric tensor whose `x' J y` has the coefficients `g[0..6]` of `[XX XY XZ YY YZ ZZ]`.
#[inline(always)]
fn tensor(g: &[f64]) -> Matrix3<f64> {
    Matrix3::new(g[0], g[1], g[2], g[1], g[3], g[4], g[2], g[4], g[5])
}

/// Adjoints of one inertial row `g . r(u, v, w, wd, a)`: returns `(u_bar, v_bar)` and adds
/// into the link's `w_bar`, `wd_bar`, `a_bar`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn inertial_row_adjoint(
    g: &[f64],
    t: &Twist,
    w: &Vector3<f64>,
    wd: &Vector3<f64>,
    a: &Vector3<f64>,
    bar_w: &mut Vector3<f64>,
    bar_wd: &mut Vector3<f64>,
    bar_a: &mut Vector3<f64>,
) -> Twist {
    let (u, v) = (&t.ang, &t.lin);
    let jg = tensor(&g[..6]);
    let mg = Vector3::new(g[idx::MX], g[idx::MY], g[idx::MZ]);
    let m = g[idx::M];
    // J: u' J_g wd + (u x w)' J_g w.
    let (jw, jwd, ju) = (jg * w, jg * wd, jg * u);
    let uw = u.cross(w);
    let mut bu = jwd + w.cross(&jw);
    *bar_wd += ju;
    *bar_w += jg * uw + jw.cross(u);
    // MS: m_g . (a x u + v x wd + (v x w) x w).
    bu += mg.cross(a);
    *bar_a += u.cross(&mg);
    let wm = w.cross(&mg);
    let mut bv = wd.cross(&mg) + w.cross(&wm);
    *bar_wd += mg.cross(v);
    *bar_w += mg.cross(&v.cross(w)) + wm.cross(v);
    // M: M_g v . a.
    bv += a * m;
    *bar_a += v * m;
    Twist { ang: bu, lin: bv }
}

/// The gradient of `sum_ic weights[i Ns + c] W_ic` (row-major `n x Ns`, as
/// [`regressor_into`](super::regressor_into)'s output) with respect to `q`, `qd`, `qdd`, at
/// the state of the last [`prepare_tangent`](super::prepare_tangent) on `data` (with the
/// same `qd`), written into `out`. Allocates nothing.
///
/// # Panics
/// When a slice's length does not fit the model.
pub fn regressor_adjoint_prepared(model: &Model, data: &Data, adj: &mut AdjointData, qd: &[f64], weights: &[f64], coulomb: Coulomb, out: [&mut [f64]; 3]) {
    let n = model.dof();
    let ncol = model.n_std();
    let [bq, bqd, bqdd] = out;
    assert!(qd.len() == n && weights.len() == n * ncol && bq.len() == n && bqd.len() == n && bqdd.len() == n && adj.twist.len() == n);
    bq.fill(0.0);
    bqd.fill(0.0);
    bqdd.fill(0.0);
    let zero = Vector3::zeros();
    adj.bar_w.fill(zero);
    adj.bar_wd.fill(zero);
    adj.bar_a.fill(zero);
    for i in 0..n {
        let g = &weights[i * ncol..(i + 1) * ncol];
        bqdd[i] += g[N_STD * i + idx::IA];
        bqd[i] += g[N_STD * i + idx::FV] + g[N_STD * i + idx::FC] * coulomb.slope(qd[i]);
        rows_adjoint(model, data, adj, i, g, bq);
    }
    for (k, m) in model.coupled_motors().iter().enumerate() {
        let col = N_STD * n + 3 * k;
        let slope = coulomb.slope(m.velocity(qd));
        let (mut s_a, mut s_v) = (0.0, 0.0);
        for (j, c) in &m.coefficients {
            let g = &weights[j * ncol..(j + 1) * ncol];
            s_a += c * g[col];
            s_v += c * (g[col + 1] + g[col + 2] * slope);
        }
        for (j, c) in &m.coefficients {
            bqdd[*j] += c * s_a;
            bqd[*j] += c * s_v;
        }
    }
    motion_adjoint(model, data, adj, qd, [bq, bqd, bqdd]);
}

/// Row `i`'s inertial coefficients: the unit twist of joint `i` carried to every link of its
/// subtree, each link's row adjoint, then the transport's adjoint back towards `i`.
fn rows_adjoint(model: &Model, data: &Data, adj: &mut AdjointData, i: usize, g: &[f64], bq: &mut [f64]) {
    let z = Vector3::z();
    let zero = Vector3::zeros();
    adj.twist[i] = match model.joint(i).kind {
        JointType::Revolute => Twist { ang: z, lin: zero },
        JointType::Prismatic => Twist { ang: zero, lin: z },
    };
    for &j in model.descendants(i) {
        let p = model.joint(j).parent.expect("a descendant has a parent");
        adj.twist[j] = data.placement[j].inv_act_twist(&adj.twist[p]);
    }
    for &j in std::iter::once(&i).chain(model.descendants(i)) {
        let gj = &g[N_STD * j..N_STD * j + 10];
        adj.bar_twist[j] = inertial_row_adjoint(gj, &adj.twist[j], &data.w[j], &data.wd[j], &data.a[j], &mut adj.bar_w[j], &mut adj.bar_wd[j], &mut adj.bar_a[j]);
    }
    for &j in model.descendants(i).iter().rev() {
        let p = model.joint(j).parent.expect("a descendant has a parent");
        let (t, bt) = (adj.twist[j], adj.bar_twist[j]);
        let x = &data.placement[j];
        // ang_j = R' ang_p, lin_j = R' (lin_p + ang_p x pos).
        bq[j] += match model.joint(j).kind {
            JointType::Revolute => bt.ang.dot(&t.ang.cross(&z)) + bt.lin.dot(&t.lin.cross(&z)),
            JointType::Prismatic => bt.lin.dot(&t.ang.cross(&z)),
        };
        let r_lin = x.rot * bt.lin;
        let r_ang = x.rot * bt.ang;
        let bp = &mut adj.bar_twist[p];
        bp.ang += r_ang + x.pos.cross(&r_lin);
        bp.lin += r_lin;
    }
}

/// The adjoint of the motion recursion (`kinematics::motion`) from the tip to the base.
fn motion_adjoint(model: &Model, data: &Data, adj: &mut AdjointData, qd: &[f64], [bq, bqd, bqdd]: [&mut [f64]; 3]) {
    let z = Vector3::z();
    for (j, joint) in model.joints().iter().enumerate().rev() {
        let x = &data.placement[j];
        let (bw, bwd, ba) = (adj.bar_w[j], adj.bar_wd[j], adj.bar_a[j]);
        let w_p = joint.parent.map_or(Vector3::zeros(), |p| data.w[p]);
        let w_in = x.rot.tr_mul(&w_p);
        // Adjoints of `R' w_p`, `R' wd_p`, `R' a_p'` (a_p' the parent's acceleration at
        // origin j).
        let (b_w_in, b_wd_in, b_a_in) = match joint.kind {
            JointType::Revolute => {
                // w = w_in + qd z, wd = wd_in + qd (w_in x z) + qdd z, a = a_in.
                bqdd[j] += bwd.z;
                bqd[j] += bw.z + bwd.dot(&w_in.cross(&z));
                (bw + z.cross(&bwd) * qd[j], bwd, ba)
            }
            JointType::Prismatic => {
                // w = w_in, wd = wd_in, a = a_in + qdd z + 2 qd (w_in x z).
                bqdd[j] += ba.z;
                bqd[j] += 2.0 * ba.dot(&w_in.cross(&z));
                (bw + z.cross(&ba) * (2.0 * qd[j]), bwd, ba)
            }
        };
        let Some(p) = joint.parent else {
            // The base: w_p = wd_p = 0, a_p = -g; only the rotation depends on q.
            if joint.kind == JointType::Revolute {
                bq[j] += b_a_in.dot(&x.rot.tr_mul(&-model.gravity).cross(&z));
            }
            continue;
        };
        let (wd_p, a_p, pos) = (data.wd[p], data.a[p], x.pos);
        let wpos = w_p.cross(&pos);
        let a_shift = a_p + wd_p.cross(&pos) + w_p.cross(&wpos);
        if joint.kind == JointType::Revolute {
            let (wd_in, a_in) = (x.rot.tr_mul(&wd_p), x.rot.tr_mul(&a_shift));
            bq[j] += b_w_in.dot(&w_in.cross(&z)) + b_wd_in.dot(&wd_in.cross(&z)) + b_a_in.dot(&a_in.cross(&z));
        }
        let (xw, xwd, xa) = (x.rot * b_w_in, x.rot * b_wd_in, x.rot * b_a_in);
        adj.bar_w[p] += xw + wpos.cross(&xa) + pos.cross(&xa.cross(&w_p));
        adj.bar_wd[p] += xwd + pos.cross(&xa);
        adj.bar_a[p] += xa;
        if joint.kind == JointType::Prismatic {
            // pos = pos0 + R z q.
            let bpos = xa.cross(&wd_p) + xa.cross(&w_p).cross(&w_p);
            bq[j] += bpos.dot(&x.rot.column(2).into_owned());
        }
    }
}
