//! The limits a design must respect: the model's, shrunk by the range fraction (the margin a
//! controller's tracking error needs), held on the dense check grid by scaling each joint's
//! coefficients (`q0 + s (q - q0)` stays inside the limits for `s <= 1`), and how much of
//! each limit a trajectory uses.

use super::problem::Problem;
use super::series::{self, RestSeries};
use super::ExciteOptions;
use crate::dynamics::{frame_poses, gravity_torque, Coulomb, Data};
use crate::error::{Error, Result};
use crate::model::{Limits, Model};

/// The model with every limit shrunk to `fraction` of itself: positions to the middle
/// `fraction` of their range (the same margin at both ends), velocity, acceleration and
/// torque limits times `fraction`. `q0` must stay inside the shrunk range.
pub fn with_range_fraction(model: &Model, fraction: f64, q0: &[f64]) -> Result<Model> {
    if !(fraction > 0.0 && fraction <= 1.0) {
        return Err(Error::setting("range-fraction", format!("{fraction}: expected a fraction in (0, 1] of every limit")));
    }
    if fraction == 1.0 {
        return Ok(model.clone());
    }
    let mut limits = Vec::with_capacity(model.dof());
    for (j, joint) in model.joints().iter().enumerate() {
        let l = joint.limits;
        let (mut q_min, mut q_max) = (l.q_min, l.q_max);
        if l.q_min.is_finite() && l.q_max.is_finite() {
            let (c, h) = (0.5 * (l.q_min + l.q_max), 0.5 * (l.q_max - l.q_min));
            (q_min, q_max) = (c - fraction * h, c + fraction * h);
        }
        if !(q0[j] > q_min && q0[j] < q_max) {
            return Err(Error::setting(
                "q0",
                format!("q0[{}] = {} is outside joint {}'s range [{q_min}, {q_max}] left by --range-fraction {fraction}", j + 1, q0[j], joint.name),
            ));
        }
        limits.push(Limits { q_min, q_max, qd_max: fraction * l.qd_max, qdd_max: fraction * l.qdd_max, tau_max: fraction * l.tau_max });
    }
    model.with_limits(&limits)
}

const SAFETY: f64 = 1.0 - 1e-6;

/// The largest factor on joint `j`'s coefficients that keeps its position, velocity and
/// acceleration inside the limits on the check grid.
pub(super) fn joint_scale(model: &Model, series: &RestSeries, x: &[f64], check: &series::Basis, j: usize) -> f64 {
    let m = series.per_joint();
    let xj = &x[j * m..(j + 1) * m];
    let l = model.joint(j).limits;
    let q0 = series.q0[j];
    let mut s = f64::INFINITY;
    // 1e-6 below the limits: the peaks between check samples and the rounding of another
    // evaluation of the same series (the trajectory written out) stay inside.
    let (q_max, q_min, qd_max, qdd_max) = (q0 + (l.q_max - q0) * SAFETY, q0 + (l.q_min - q0) * SAFETY, l.qd_max * SAFETY, l.qdd_max * SAFETY);
    for r in 0..check.t.len() {
        let dot = |b: &nalgebra::DMatrix<f64>| xj.iter().enumerate().map(|(k, c)| b[(r, k)] * c).sum::<f64>();
        let (e, v, a) = (dot(&check.q), dot(&check.v), dot(&check.a));
        if e > 0.0 {
            s = s.min((q_max - q0) / e);
        } else if e < 0.0 {
            s = s.min((q_min - q0) / e);
        }
        if v != 0.0 {
            s = s.min(qd_max / v.abs());
        }
        if a != 0.0 {
            s = s.min(qdd_max / a.abs());
        }
    }
    s
}

/// Whether the torque and Cartesian limits hold for `x` on the check grid.
fn nonlinear_limits_hold(problem: &Problem, o: &ExciteOptions, x: &[f64], check: &series::Basis) -> bool {
    let n = problem.model.dof();
    if o.torque_limits {
        let (_, tau) = problem.regressor(x, check, Coulomb::Sign);
        for (k, t) in tau.iter().enumerate() {
            if t.abs() > problem.model.joint(k % n).limits.tau_max {
                return false;
            }
        }
    }
    let rows = o.cartesian.rows();
    rows.is_empty() || problem.origins(x, check).iter().all(|p| rows.iter().all(|&(c, lo, hi)| p[c] >= lo && p[c] <= hi))
}

/// Scale `x` onto the limits: each joint by its own factor (`cap` at most; `INFINITY` lets a
/// random series grow to touch its limits), then all together by bisection until the torque
/// and Cartesian limits hold.
pub(super) fn make_feasible(problem: &Problem, o: &ExciteOptions, x: &mut [f64], check: &series::Basis, cap: f64) {
    let m = problem.series.per_joint();
    for j in 0..problem.model.dof() {
        let s = joint_scale(problem.model, &problem.series, x, check, j).min(cap);
        if s.is_finite() {
            x[j * m..(j + 1) * m].iter_mut().for_each(|c| *c *= s);
        }
    }
    if (o.torque_limits || !o.cartesian.is_empty()) && !nonlinear_limits_hold(problem, o, x, check) {
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            let trial: Vec<f64> = x.iter().map(|c| c * mid).collect();
            if nonlinear_limits_hold(problem, o, &trial, check) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        x.iter_mut().for_each(|c| *c *= lo);
    }
}

/// The rest position must satisfy the nonlinear limits (torque, Cartesian), or no motion
/// from it can.
pub(super) fn rest_is_feasible(model: &Model, o: &ExciteOptions, q0: &[f64]) -> Result<()> {
    let mut data = Data::new(model);
    if o.torque_limits {
        let mut g = vec![0.0; model.dof()];
        gravity_torque(model, &mut data, q0, &mut g);
        for (j, t) in g.iter().enumerate() {
            let lim = model.joint(j).limits.tau_max;
            if t.abs() >= lim {
                return Err(Error::setting(
                    "q0",
                    format!("holding q0 takes {t:.4} N m at joint {} (limit {lim}): no trajectory from it respects the torque limits", model.joint(j).name),
                ));
            }
        }
    }
    if o.cartesian.is_empty() {
        return Ok(());
    }
    let poses = frame_poses(model, &mut data, q0);
    for (j, p) in poses.iter().enumerate() {
        for (c, lo, hi) in o.cartesian.rows() {
            if p.pos[c] < lo || p.pos[c] > hi {
                return Err(Error::setting(
                    "cartesian",
                    format!(
                        "at q0 the origin of link {} has {} = {:.4} m, outside [{lo}, {hi}]: no trajectory from q0 respects the bounds",
                        model.joint(j).name,
                        ["x", "y", "z"][c],
                        p.pos[c]
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Peak use of each of the model's own limits over the check grid, per joint:
/// `[position, velocity, acceleration, torque]` as fractions of the limit (position: of the
/// way from `q0` to the end it heads for), `None` where the joint has no such limit.
pub(super) fn limit_use(problem: &Problem, model: &Model, x: &[f64], check: &series::Basis) -> Vec<[Option<f64>; 4]> {
    let n = model.dof();
    let [q, qd, qdd] = problem.states(x, check);
    let (_, tau) = problem.regressor(x, check, Coulomb::Sign);
    (0..n)
        .map(|j| {
            let l = model.joint(j).limits;
            let q0 = problem.series.q0[j];
            let mut u = [0.0f64; 4];
            for s in 0..check.t.len() {
                let v = q[s * n + j];
                let room = if v >= q0 { l.q_max - q0 } else { q0 - l.q_min };
                u[0] = u[0].max((v - q0).abs() / room);
                u[1] = u[1].max(qd[s * n + j].abs() / l.qd_max);
                u[2] = u[2].max(qdd[s * n + j].abs() / l.qdd_max);
                u[3] = u[3].max(tau[s * n + j].abs() / l.tau_max);
            }
            let has = [l.q_min.is_finite() || l.q_max.is_finite(), l.qd_max.is_finite(), l.qdd_max.is_finite(), l.tau_max.is_finite()];
            std::array::from_fn(|k| has[k].then_some(u[k]))
        })
        .collect()
}
