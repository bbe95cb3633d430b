//! The criterion's gradient over the free coefficients by the chain rule
//! `df/dx = sum_s <2 W_s G, dW_s/dq> Bq_s + <., dW_s/dqd> Bv_s + <., dW_s/dqdd> Ba_s`,
//! in two ways that agree to rounding (`tests/suite/excite.rs`):
//! - [`Gradient::Adjoint`] (the default): one reverse pass of the regressor per sample
//!   ([`regressor_adjoint_prepared`]), and one more per sample for the torque constraints'
//!   `JF1' d`;
//! - [`Gradient::Tangent`]: `3n` forward tangents per sample, each contracted with `2 W G`,
//!   which also give `dtau/d(q, qd, qdd)` for the torque constraints. Kept as the reference
//!   the adjoint is measured against (`cargo bench --bench excite`).

use super::problem::Problem;
use crate::dynamics::{prepare_tangent, regressor_adjoint_prepared, regressor_tangent_prepared, AdjointData, Data, TangentData};
use nalgebra::DMatrix;

/// How the design's gradient is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Gradient {
    #[default]
    Adjoint,
    Tangent,
}

/// `sum_s sum_j (dL_s/dq_j Bq_s + dL_s/dqd_j Bv_s + dL_s/dqdd_j Ba_s)` into `grad`, for
/// per-sample gradients `d[s][order][j]`.
fn chain(problem: &Problem, s: usize, d: [&[f64]; 3], grad: &mut [f64]) {
    let m = problem.series.per_joint();
    let bases = [&problem.basis.q, &problem.basis.v, &problem.basis.a];
    for (order, b) in bases.iter().enumerate() {
        for (j, &dj) in d[order].iter().enumerate() {
            if dj != 0.0 {
                for k in 0..m {
                    grad[j * m + k] += dj * b[(s, k)];
                }
            }
        }
    }
}

/// The gradient of `sum_s <weights_s, W_s>` over `x`, for per-sample weights on the
/// regressor's standard entries written by `fill(s, G_s)` (row-major `n x Ns`; entries it
/// leaves alone stay zero).
pub fn adjoint(problem: &Problem, states: &[Vec<f64>; 3], mut fill: impl FnMut(usize, &mut [f64]), grad: &mut [f64]) {
    let model = problem.model;
    let n = model.dof();
    let mut data = Data::new(model);
    let mut adj = AdjointData::new(model);
    let mut g = vec![0.0; n * model.n_std()];
    let (mut bq, mut bqd, mut bqdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    grad.fill(0.0);
    for s in 0..problem.samples() {
        let r = s * n..(s + 1) * n;
        let st = [&states[0][r.clone()], &states[1][r.clone()], &states[2][r]];
        fill(s, &mut g);
        prepare_tangent(model, &mut data, st);
        regressor_adjoint_prepared(model, &data, &mut adj, st[1], &g, problem.coulomb, [&mut bq, &mut bqd, &mut bqdd]);
        chain(problem, s, [&bq, &bqd, &bqdd], grad);
    }
}

/// Per-sample weights `2 W G` of the criterion on the base columns.
pub fn criterion_weights<'a>(problem: &'a Problem, gw: &'a DMatrix<f64>) -> impl FnMut(usize, &mut [f64]) + 'a {
    let n = problem.model.dof();
    let ncol = problem.model.n_std();
    move |s, g| {
        for i in 0..n {
            for (b, &c) in problem.columns.iter().enumerate() {
                g[i * ncol + c] = gw[(s * n + i, b)];
            }
        }
    }
}

/// The tangent way: the gradient into `grad` and, when `dtau` is not empty,
/// `dtau_s / d(q|qd|qdd)_i` into it (`[s][order][i][row]`).
pub fn tangent(problem: &Problem, states: &[Vec<f64>; 3], gw: &DMatrix<f64>, chi: &[f64], grad: &mut [f64], dtau: &mut [f64]) {
    let model = problem.model;
    let n = model.dof();
    let nstd = model.n_std();
    let mut data = Data::new(model);
    let mut tan = TangentData::new(model);
    let mut dw = vec![0.0; n * nstd];
    let want_tau = !dtau.is_empty();
    let (zero, mut e) = (vec![0.0; n], vec![0.0; n]);
    let mut d = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    grad.fill(0.0);
    for s in 0..problem.samples() {
        let r = s * n..(s + 1) * n;
        let st = [&states[0][r.clone()], &states[1][r.clone()], &states[2][r]];
        prepare_tangent(model, &mut data, st);
        for order in 0..3 {
            for j in 0..n {
                e[j] = 1.0;
                let mut dir = [&zero[..], &zero[..], &zero[..]];
                dir[order] = &e;
                regressor_tangent_prepared(model, &data, &mut tan, st[1], dir, problem.coulomb, &mut dw);
                e[j] = 0.0;
                let mut contraction = 0.0;
                for i in 0..n {
                    let di = &dw[i * nstd..(i + 1) * nstd];
                    for (b, &col) in problem.columns.iter().enumerate() {
                        contraction += gw[(s * n + i, b)] * di[col];
                    }
                    if want_tau {
                        dtau[((s * 3 + order) * n + j) * n + i] = di.iter().zip(chi).map(|(a, b)| a * b).sum();
                    }
                }
                d[order][j] = contraction;
            }
        }
        chain(problem, s, [&d[0], &d[1], &d[2]], grad);
    }
}
