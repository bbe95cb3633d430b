//! The kernels over many states at once (the Python package's batched calls, an offline
//! regressor over a log): states row-major `N x n`, split into contiguous chunks over
//! `threads` scoped threads, each with its own [`Data`]. Results are bit-identical to the
//! one-state calls, whatever the thread count.

use super::{forward_dynamics, mass_matrix, regressor_into, rnea, Coulomb, Data};
use crate::error::Result;
use crate::model::Model;

pub use crate::parallel::thread_count;

/// Run `f(data, state index, output chunk of `per` values)` for every state, in parallel.
fn for_each_state<F>(model: &Model, states: usize, per: usize, out: &mut [f64], threads: usize, f: F) -> Result<()>
where
    F: Fn(&mut Data, usize, &mut [f64]) -> Result<()> + Sync,
{
    assert_eq!(out.len(), states * per);
    let threads = thread_count(threads, states);
    if states == 0 {
        return Ok(());
    }
    let chunk = states.div_ceil(threads);
    std::thread::scope(|scope| {
        let handles: Vec<_> = out
            .chunks_mut(chunk * per)
            .enumerate()
            .map(|(c, block)| {
                let f = &f;
                scope.spawn(move || {
                    let mut data = Data::new(model);
                    for (k, o) in block.chunks_mut(per).enumerate() {
                        f(&mut data, c * chunk + k, o)?;
                    }
                    Ok(())
                })
            })
            .collect();
        handles.into_iter().try_for_each(|h| h.join().expect("a batch thread panicked"))
    })
}

/// Slices `s` of the row-major state arrays.
fn row(x: &[f64], n: usize, s: usize) -> &[f64] {
    &x[s * n..(s + 1) * n]
}

/// Standard regressors of `N` states into `out` (`N n x Ns`, row-major: the rows of state `s`
/// are rows `s n .. s n + n`).
pub fn regressor_batch(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], coulomb: Coulomb, out: &mut [f64], threads: usize) {
    let n = model.dof();
    let states = q.len() / n.max(1);
    assert!(q.len() == states * n && qd.len() == q.len() && qdd.len() == q.len());
    for_each_state(model, states, n * model.n_std(), out, threads, |data, s, o| {
        regressor_into(model, data, row(q, n, s), row(qd, n, s), row(qdd, n, s), coulomb, o);
        Ok(())
    })
    .expect("the regressor does not fail")
}

/// Inverse dynamics of `N` states into `out` (`N x n`).
pub fn rnea_batch(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], coulomb: Coulomb, out: &mut [f64], threads: usize) {
    let n = model.dof();
    let states = q.len() / n.max(1);
    assert!(q.len() == states * n && qd.len() == q.len() && qdd.len() == q.len());
    for_each_state(model, states, n, out, threads, |data, s, o| {
        rnea(model, data, row(q, n, s), row(qd, n, s), row(qdd, n, s), coulomb, o);
        Ok(())
    })
    .expect("the IDM does not fail")
}

/// Inertia matrices of `N` configurations into `out` (`N x n x n`, each row-major).
pub fn mass_matrix_batch(model: &Model, q: &[f64], out: &mut [f64], threads: usize) {
    let n = model.dof();
    let states = q.len() / n.max(1);
    assert!(q.len() == states * n);
    for_each_state(model, states, n * n, out, threads, |data, s, o| {
        let m = mass_matrix(model, data, row(q, n, s));
        for i in 0..n {
            for j in 0..n {
                o[i * n + j] = m[(i, j)];
            }
        }
        Ok(())
    })
    .expect("the CRBA does not fail")
}

/// Forward dynamics of `N` states into `out` (`N x n`); the first failure (an inertia matrix
/// that is not positive definite) is returned.
pub fn forward_dynamics_batch(model: &Model, q: &[f64], qd: &[f64], tau: &[f64], coulomb: Coulomb, out: &mut [f64], threads: usize) -> Result<()> {
    let n = model.dof();
    let states = q.len() / n.max(1);
    assert!(q.len() == states * n && qd.len() == q.len() && tau.len() == q.len());
    for_each_state(model, states, n, out, threads, |data, s, o| forward_dynamics(model, data, row(q, n, s), row(qd, n, s), row(tau, n, s), coulomb, o))
}
