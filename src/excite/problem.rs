//! The design problem over the free Fourier coefficients `x`: the criterion of the base
//! regressor sampled along the series, its gradient by the chain rule
//! `df/dx = sum_s <2 W_s G, dW_s/dq> Bq_s + <., dW_s/dqd> Bv_s + <., dW_s/dqdd> Ba_s`
//! (the regressor's tangent, [`regressor_tangent_into`]), and the constraints `F1(x) in C`:
//! joint limits (linear in `x`), torques through the IDM, link origins in Cartesian bounds.

use super::criterion::{Criterion, Information};
use super::series::{Basis, RestSeries};
use super::gradient::{self, Gradient};
use crate::dynamics::{frame_poses, regressor_into, Coulomb, Data};
use crate::model::{JointType, Model};
use nalgebra::DMatrix;
use std::cell::RefCell;

/// Cartesian bounds on the origins of the links' frames (base frame, metres).
#[derive(Debug, Clone, Default)]
pub struct Cartesian {
    /// Every link origin at or above this height.
    pub floor: Option<f64>,
    /// Every link origin inside `[min, max]`.
    pub bounds: Option<([f64; 3], [f64; 3])>,
}

impl Cartesian {
    pub fn is_empty(&self) -> bool {
        self.floor.is_none() && self.bounds.is_none()
    }
    /// `(coordinate, lower, upper)` of every bounded coordinate.
    pub fn rows(&self) -> Vec<(usize, f64, f64)> {
        let mut r = Vec::new();
        for c in 0..3 {
            let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
            if let Some((a, b)) = self.bounds {
                lo = a[c];
                hi = b[c];
            }
            if c == 2 {
                if let Some(f) = self.floor {
                    lo = lo.max(f);
                }
            }
            if lo.is_finite() || hi.is_finite() {
                r.push((c, lo, hi));
            }
        }
        r
    }
}

/// A joint-limit row: joint, derivative order (0 position, 1 velocity, 2 acceleration),
/// centre and half-width of the allowed interval.
#[derive(Debug, Clone, Copy)]
struct LimitRow {
    joint: usize,
    order: usize,
    centre: f64,
    half: f64,
}

/// What the optimiser evaluates, with the last point's regressor and tangents cached (the
/// augmented Lagrangian asks for the cost, the constraints and their Jacobian at one point).
pub struct Problem<'a> {
    pub model: &'a Model,
    pub series: RestSeries,
    pub basis: Basis,
    pub criterion: Criterion,
    /// Base columns of the standard regressor.
    pub columns: Vec<usize>,
    /// The Coulomb term inside the optimiser (smoothed; the figures use `sign`).
    pub coulomb: Coulomb,
    /// The model's standard parameters (for the torques).
    chi: Vec<f64>,
    limits: Vec<LimitRow>,
    torques: Vec<(usize, f64)>,
    cartesian: Vec<(usize, f64, f64)>,
    /// Fraction of each limit kept free inside the optimiser.
    pub margin: f64,
    /// Power-mean softness of the `cond` criterion (0: exact), see [`Information::objective`].
    pub softness: std::cell::Cell<f64>,
    /// How the gradient is computed (see [`Gradient`]).
    pub gradient: Gradient,
    cache: RefCell<Cache>,
    pub evaluations: RefCell<(usize, usize)>,
}

#[derive(Default)]
struct Cache {
    x: Vec<f64>,
    w: Option<DMatrix<f64>>,
    info: Option<Information>,
    tau: Vec<f64>,
    origins: Vec<[f64; 3]>,
    gx: Vec<f64>,
    /// Softness the gradient was computed with.
    gsoft: f64,
    grad: Vec<f64>,
    /// `q`, `qd`, `qdd` at `gx`.
    states: [Vec<f64>; 3],
    /// `dtau_s / d(q|qd|qdd)_i`: `[s][order][i][row]` (the tangent way only).
    dtau: Vec<f64>,
    /// `d origin_{s,l} / dq_i`: `[s][l][i][coordinate]`.
    dorigin: Vec<f64>,
}

impl<'a> Problem<'a> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: &'a Model,
        series: RestSeries,
        samples: usize,
        criterion: Criterion,
        columns: Vec<usize>,
        coulomb: Coulomb,
        torque_limits: bool,
        cartesian: &Cartesian,
        margin: f64,
    ) -> Problem<'a> {
        let basis = series.basis(samples);
        let mut limits = Vec::new();
        for (j, joint) in model.joints().iter().enumerate() {
            let l = joint.limits;
            if l.q_min.is_finite() && l.q_max.is_finite() {
                limits.push(LimitRow { joint: j, order: 0, centre: 0.5 * (l.q_min + l.q_max), half: 0.5 * (l.q_max - l.q_min) });
            }
            for (order, lim) in [(1, l.qd_max), (2, l.qdd_max)] {
                if lim.is_finite() {
                    limits.push(LimitRow { joint: j, order, centre: 0.0, half: lim });
                }
            }
        }
        let torques = if torque_limits {
            model.joints().iter().enumerate().filter(|(_, j)| j.limits.tau_max.is_finite()).map(|(i, j)| (i, j.limits.tau_max)).collect()
        } else {
            Vec::new()
        };
        Problem {
            model,
            series,
            basis,
            criterion,
            columns,
            coulomb,
            chi: model.standard_parameters(),
            limits,
            torques,
            cartesian: cartesian.rows(),
            margin,
            softness: std::cell::Cell::new(0.0),
            gradient: Gradient::default(),
            cache: RefCell::new(Cache::default()),
            evaluations: RefCell::new((0, 0)),
        }
    }

    pub fn n_free(&self) -> usize {
        self.series.n_free()
    }
    pub fn samples(&self) -> usize {
        self.basis.t.len()
    }
    fn n_links(&self) -> usize {
        if self.cartesian.is_empty() {
            0
        } else {
            self.model.dof()
        }
    }
    /// Number of constraint rows `F1`.
    pub fn n_constraints(&self) -> usize {
        self.samples() * (self.limits.len() + self.torques.len() + self.n_links() * self.cartesian.len())
    }

    /// `q`, `qd`, `qdd` of every sample (row-major, sample after sample).
    pub fn states(&self, x: &[f64], basis: &Basis) -> [Vec<f64>; 3] {
        let n = self.model.dof();
        let m = self.series.per_joint();
        let ns = basis.t.len();
        let mut out = [vec![0.0; ns * n], vec![0.0; ns * n], vec![0.0; ns * n]];
        for (k, b) in [&basis.q, &basis.v, &basis.a].into_iter().enumerate() {
            for j in 0..n {
                let xj = &x[j * m..(j + 1) * m];
                let base = if k == 0 { self.series.q0[j] } else { 0.0 };
                for s in 0..ns {
                    let mut v = base;
                    for (i, c) in xj.iter().enumerate() {
                        v += b[(s, i)] * c;
                    }
                    out[k][s * n + j] = v;
                }
            }
        }
        out
    }

    /// The stacked base regressor at `x` with `coulomb` over `basis`' samples, and the torques.
    pub fn regressor(&self, x: &[f64], basis: &Basis, coulomb: Coulomb) -> (DMatrix<f64>, Vec<f64>) {
        let n = self.model.dof();
        let ns = basis.t.len();
        let nstd = self.model.n_std();
        let [q, qd, qdd] = self.states(x, basis);
        let mut data = Data::new(self.model);
        let mut row = vec![0.0; n * nstd];
        let mut w = DMatrix::zeros(ns * n, self.columns.len());
        let mut tau = vec![0.0; ns * n];
        for s in 0..ns {
            let r = s * n..(s + 1) * n;
            regressor_into(self.model, &mut data, &q[r.clone()], &qd[r.clone()], &qdd[r], coulomb, &mut row);
            for i in 0..n {
                let ri = &row[i * nstd..(i + 1) * nstd];
                for (b, &c) in self.columns.iter().enumerate() {
                    w[(s * n + i, b)] = ri[c];
                }
                tau[s * n + i] = ri.iter().zip(&self.chi).map(|(a, b)| a * b).sum();
            }
        }
        (w, tau)
    }

    fn ensure(&self, x: &[f64]) {
        let mut c = self.cache.borrow_mut();
        if c.w.is_some() && c.x == x {
            return;
        }
        self.evaluations.borrow_mut().0 += 1;
        let (w, tau) = self.regressor(x, &self.basis, self.coulomb);
        c.info = Some(Information::of(&w));
        c.w = Some(w);
        c.tau = tau;
        c.origins = if self.n_links() > 0 { self.origins(x, &self.basis) } else { Vec::new() };
        c.x = x.to_vec();
        c.gx.clear();
    }

    /// The origin of every link's frame at every sample of `basis` (sample after sample).
    pub fn origins(&self, x: &[f64], basis: &Basis) -> Vec<[f64; 3]> {
        let n = self.model.dof();
        let [q, _, _] = self.states(x, basis);
        let mut data = Data::new(self.model);
        let mut out = Vec::with_capacity(basis.t.len() * n);
        for s in 0..basis.t.len() {
            for p in frame_poses(self.model, &mut data, &q[s * n..(s + 1) * n]) {
                out.push([p.pos.x, p.pos.y, p.pos.z]);
            }
        }
        out
    }

    pub fn objective(&self, x: &[f64]) -> f64 {
        self.ensure(x);
        self.cache.borrow().info.as_ref().expect("ensured").objective(self.criterion, self.softness.get())
    }

    /// The objective's gradient, and the sensitivities the constraints' Jacobian needs.
    fn ensure_gradient(&self, x: &[f64]) {
        self.ensure(x);
        let mut guard = self.cache.borrow_mut();
        let c = &mut *guard;
        if c.gx == x && c.gsoft == self.softness.get() {
            return;
        }
        self.evaluations.borrow_mut().1 += 1;
        let n = self.model.dof();
        let w = c.w.as_ref().expect("ensured");
        let gw = 2.0 * w * c.info.as_ref().expect("ensured").gram_gradient(self.criterion, self.softness.get());
        let states = self.states(x, &self.basis);
        let mut grad = vec![0.0; self.n_free()];
        match self.gradient {
            Gradient::Adjoint => {
                gradient::adjoint(self, &states, gradient::criterion_weights(self, &gw), &mut grad);
                c.dtau.clear();
            }
            Gradient::Tangent => {
                c.dtau.resize(if self.torques.is_empty() { 0 } else { self.samples() * 3 * n * n }, 0.0);
                gradient::tangent(self, &states, &gw, &self.chi, &mut grad, &mut c.dtau);
            }
        }
        if self.n_links() > 0 {
            c.dorigin = self.origin_jacobians(&states[0]);
        }
        c.states = states;
        c.grad = grad;
        c.gx = x.to_vec();
        c.gsoft = self.softness.get();
    }

    /// `d origin_l / dq_i` for every sample: `z_i x (p_l - p_i)` for a revolute ancestor `i`,
    /// `z_i` for a prismatic one.
    fn origin_jacobians(&self, q: &[f64]) -> Vec<f64> {
        let n = self.model.dof();
        let mut data = Data::new(self.model);
        let mut out = vec![0.0; self.samples() * n * n * 3];
        for s in 0..self.samples() {
            let poses = frame_poses(self.model, &mut data, &q[s * n..(s + 1) * n]);
            for i in 0..n {
                let z = poses[i].rot.column(2).into_owned();
                let mut links = vec![i];
                links.extend_from_slice(self.model.descendants(i));
                for l in links {
                    let d = match self.model.joint(i).kind {
                        JointType::Revolute => z.cross(&(poses[l].pos - poses[i].pos)),
                        JointType::Prismatic => z,
                    };
                    for k in 0..3 {
                        out[((s * n + l) * n + i) * 3 + k] = d[k];
                    }
                }
            }
        }
        out
    }

    pub fn gradient(&self, x: &[f64], out: &mut [f64]) {
        self.ensure_gradient(x);
        out.copy_from_slice(&self.cache.borrow().grad);
    }

    /// Lower and upper ends of the set `C` for every row of `F1`.
    pub fn constraint_set(&self) -> (Vec<f64>, Vec<f64>) {
        self.constraint_set_with(self.margin)
    }

    /// [`constraint_set`](Self::constraint_set) with the limit rows' margin `margin`
    /// (0: the limits themselves).
    pub fn constraint_set_with(&self, margin: f64) -> (Vec<f64>, Vec<f64>) {
        let (mut lo, mut hi) = (Vec::new(), Vec::new());
        let inner = 1.0 - margin;
        for _ in 0..self.samples() {
            for _ in &self.limits {
                lo.push(-inner);
                hi.push(inner);
            }
            for _ in &self.torques {
                lo.push(-inner);
                hi.push(inner);
            }
            for _ in 0..self.n_links() {
                for &(_, a, b) in &self.cartesian {
                    lo.push(a);
                    hi.push(b);
                }
            }
        }
        (lo, hi)
    }

    /// `F1(x)`: every limit row scaled to `[-1, 1]`, torques over their limits, origins in m.
    pub fn constraints(&self, x: &[f64], out: &mut [f64]) {
        self.ensure(x);
        let c = self.cache.borrow();
        let n = self.model.dof();
        let m = self.series.per_joint();
        let bases = [&self.basis.q, &self.basis.v, &self.basis.a];
        let mut r = 0;
        for s in 0..self.samples() {
            for l in &self.limits {
                let xj = &x[l.joint * m..(l.joint + 1) * m];
                let b = bases[l.order];
                let mut v = if l.order == 0 { self.series.q0[l.joint] } else { 0.0 };
                for (k, cf) in xj.iter().enumerate() {
                    v += b[(s, k)] * cf;
                }
                out[r] = (v - l.centre) / l.half;
                r += 1;
            }
            for &(j, lim) in &self.torques {
                out[r] = c.tau[s * n + j] / lim;
                r += 1;
            }
            for l in 0..self.n_links() {
                for &(k, _, _) in &self.cartesian {
                    out[r] = c.origins[s * n + l][k];
                    r += 1;
                }
            }
        }
    }

    /// `JF1(x)' d`.
    pub fn constraints_jacobian_t(&self, x: &[f64], d: &[f64], out: &mut [f64]) {
        self.ensure_gradient(x);
        let c = self.cache.borrow();
        let mut torque_part = vec![0.0; if self.gradient == Gradient::Adjoint && !self.torques.is_empty() { out.len() } else { 0 }];
        if !torque_part.is_empty() {
            self.torque_rows_adjoint(&c.states, d, &mut torque_part);
        }
        let n = self.model.dof();
        let m = self.series.per_joint();
        let bases = [&self.basis.q, &self.basis.v, &self.basis.a];
        out.fill(0.0);
        let mut r = 0;
        for s in 0..self.samples() {
            for l in &self.limits {
                let b = bases[l.order];
                let f = d[r] / l.half;
                r += 1;
                if f != 0.0 {
                    for k in 0..m {
                        out[l.joint * m + k] += f * b[(s, k)];
                    }
                }
            }
            for &(j, lim) in &self.torques {
                let f = d[r] / lim;
                r += 1;
                if f == 0.0 || c.dtau.is_empty() {
                    continue;
                }
                for (order, b) in bases.iter().enumerate() {
                    for i in 0..n {
                        let sens = f * c.dtau[((s * 3 + order) * n + i) * n + j];
                        for k in 0..m {
                            out[i * m + k] += sens * b[(s, k)];
                        }
                    }
                }
            }
            for l in 0..self.n_links() {
                for &(coord, _, _) in &self.cartesian {
                    let f = d[r];
                    r += 1;
                    if f == 0.0 {
                        continue;
                    }
                    for i in 0..n {
                        let sens = f * c.dorigin[((s * n + l) * n + i) * 3 + coord];
                        for k in 0..m {
                            out[i * m + k] += sens * self.basis.q[(s, k)];
                        }
                    }
                }
            }
        }
        out.iter_mut().zip(&torque_part).for_each(|(o, t)| *o += t);
    }

    /// The torque rows' part of `JF1' d` by the adjoint: `sum_sj (d_sj / lim_j) tau_sj` is
    /// the regressor paired with the weights `(d_sj / lim_j) chi`.
    fn torque_rows_adjoint(&self, states: &[Vec<f64>; 3], d: &[f64], out: &mut [f64]) {
        let ncol = self.model.n_std();
        let per_sample = self.limits.len() + self.torques.len() + self.n_links() * self.cartesian.len();
        let fill = |s: usize, g: &mut [f64]| {
            for (t, &(j, lim)) in self.torques.iter().enumerate() {
                let f = d[s * per_sample + self.limits.len() + t] / lim;
                g[j * ncol..(j + 1) * ncol].iter_mut().zip(&self.chi).for_each(|(gc, chi)| *gc = f * chi);
            }
        };
        gradient::adjoint(self, states, fill, out);
    }
}
