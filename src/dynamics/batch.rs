//! The kernels over many states at once (the Python package's batched calls, an offline
//! regressor over a log): states row-major `N x n`, split into contiguous chunks over
//! `threads` scoped threads, each with its own [`Data`]. The IDM, the inertia matrix and
//! forward dynamics are bit-identical to the one-state calls; the regressor runs several
//! states per vector register ([`regressor_lanes`](super::regressor_lanes)) and agrees with
//! the one-state call to within 8 ulps of its largest entry. No result depends on the thread
//! count.

use super::regressor_lanes::{regressor_lanes, LaneWork};
use super::{forward_dynamics, mass_matrix, rnea, Coulomb, Data};
use crate::error::Result;
use crate::model::Model;
use crate::simd::{self, LaneKernel};

/// Outputs larger than this are written with non-temporal stores (they would not stay in
/// the caches anyway): plain stores write them 2.5-3.3 times slower here (NOTES.md, issue 15).
const STREAM_BYTES: usize = 32 << 20;

pub use crate::parallel::thread_count;

/// Run `f(data, state index, output chunk of `per` values)` for every state, in parallel.
fn for_each_state<F>(model: &Model, states: usize, per: usize, out: &mut [f64], threads: usize, f: F) -> Result<()>
where
    F: Fn(&mut Data, usize, &mut [f64]) -> Result<()> + Sync,
{
    for_each_part(states, per, out, threads, 1, |first, part| {
        let mut data = Data::new(model);
        part.chunks_mut(per).enumerate().try_for_each(|(k, o)| f(&mut data, first + k, o))
    })
}

/// Split `out` (`states x per`) into contiguous parts of whole `granule`s of states, one per
/// thread, and run `f(first state, part)` on each: on this thread when there is one part
/// (spawning one costs more than a few states). The first failure is returned.
fn for_each_part<F>(states: usize, per: usize, out: &mut [f64], threads: usize, granule: usize, f: F) -> Result<()>
where
    F: Fn(usize, &mut [f64]) -> Result<()> + Sync,
{
    assert_eq!(out.len(), states * per);
    if states == 0 || per == 0 {
        return Ok(());
    }
    let chunk = states.div_ceil(thread_count(threads, states)).div_ceil(granule) * granule;
    if chunk >= states {
        return f(0, out);
    }
    std::thread::scope(|scope| {
        let handles: Vec<_> = out
            .chunks_mut(chunk * per)
            .enumerate()
            .map(|(c, part)| {
                let f = &f;
                scope.spawn(move || f(c * chunk, part))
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
/// are rows `s n .. s n + n`), computed `L` states at a time in vector lanes.
pub fn regressor_batch(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], coulomb: Coulomb, out: &mut [f64], threads: usize) {
    let n = model.dof();
    let states = q.len() / n.max(1);
    assert!(q.len() == states * n && qd.len() == q.len() && qdd.len() == q.len());
    let per = n * model.n_std();
    let stream = out.len() * 8 > STREAM_BYTES;
    // Whole blocks of 8 states per thread (a multiple of every lane count).
    for_each_part(states, per, out, threads, 8, |first, part| {
        let count = part.len() / per;
        simd::dispatch(RegressorLanes { model, q, qd, qdd, coulomb, first, count, out: part, stream });
        Ok(())
    })
    .expect("the regressor does not fail")
}

/// The regressors of states `first .. first + count` into `out`, `L` at a time.
struct RegressorLanes<'a> {
    model: &'a Model,
    q: &'a [f64],
    qd: &'a [f64],
    qdd: &'a [f64],
    coulomb: Coulomb,
    first: usize,
    count: usize,
    out: &'a mut [f64],
    stream: bool,
}

impl LaneKernel for RegressorLanes<'_> {
    type Output = ();
    #[inline(always)]
    fn run<const L: usize>(self) {
        let mut work = LaneWork::<L>::new(self.model);
        let per = self.out.len() / self.count;
        let last = self.first + self.count - 1;
        for (b, dst) in self.out.chunks_mut(L * per).enumerate() {
            let start = self.first + b * L;
            // A short last block repeats its last state in the spare lanes.
            let rows: [usize; L] = std::array::from_fn(|l| (start + l).min(last));
            regressor_lanes(self.model, &mut work, self.q, self.qd, self.qdd, &rows, self.coulomb);
            if dst.len() == L * per {
                simd::lanes_to_rows(&work.lanes, dst, self.stream, &mut work.stage);
            } else {
                simd::lanes_to_first_rows(&work.lanes, dst);
            }
        }
        if self.stream {
            simd::fence();
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::example_model;

    /// Every lane count, compiled at the baseline or for the widest unit, gives the same bits:
    /// the lane count only changes how many states share a register.
    #[test]
    fn the_regressor_batch_does_not_depend_on_the_lane_count() {
        let model = example_model("tx40").unwrap().unwrap();
        let (n, per) = (model.dof(), model.dof() * model.n_std());
        let states = 21;
        let x = |k: usize, scale: f64| (0..states * n).map(|i| scale * ((i * 7 + k) as f64 * 0.37).sin()).collect::<Vec<_>>();
        let (q, qd, qdd) = (x(1, 3.0), x(2, 2.0), x(3, 10.0));
        let run = |lanes: usize| {
            let mut out = vec![f64::NAN; states * per];
            let job = RegressorLanes { model: &model, q: &q, qd: &qd, qdd: &qdd, coulomb: Coulomb::Sign, first: 0, count: states, out: &mut out, stream: false };
            match lanes {
                0 => simd::dispatch(job),
                2 => job.run::<2>(),
                4 => job.run::<4>(),
                _ => job.run::<8>(),
            }
            out
        };
        let widest = run(0);
        assert!(widest.iter().all(|v| v.is_finite()));
        for lanes in [2, 4, 8] {
            assert!(run(lanes) == widest, "{lanes} lanes at the baseline differ from the dispatched width");
        }
    }
}
