//! Reference trajectories `q_r, qd_r, qdd_r`, noise-free and analytic (paper section V-A:
//! the IDIM-ILIC regressor is built from them). Evaluating allocates nothing.

mod fourier;
mod sampled;
mod trapezoidal;

pub use fourier::Fourier;
pub use sampled::Sampled;
pub use trapezoidal::{Move, Trapezoidal};

/// A joint-space reference trajectory.
pub trait Trajectory: Send + Sync {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Position, velocity and acceleration at time `t` into the three buffers.
    fn eval(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]);
    /// The period, if the trajectory repeats.
    fn period(&self) -> Option<f64> {
        None
    }
    /// The first time strictly inside `(t0, t1)` (by more than 1e-9 s) where the acceleration
    /// jumps, if any: a hold that contains one is averaged piece by piece.
    fn next_switch(&self, _t0: f64, _t1: f64) -> Option<f64> {
        None
    }
}

impl<T: Trajectory + ?Sized> Trajectory for Box<T> {
    fn dof(&self) -> usize {
        (**self).dof()
    }
    fn eval(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        (**self).eval(t, q, qd, qdd)
    }
    fn period(&self) -> Option<f64> {
        (**self).period()
    }
    fn next_switch(&self, t0: f64, t1: f64) -> Option<f64> {
        (**self).next_switch(t0, t1)
    }
}

/// A trajectory followed until `t_stop`, then held at rest where it was: a scenario that
/// stops exciting (loss of persistent excitation, paper section V-E).
pub struct HoldAfter<T: Trajectory> {
    pub inner: T,
    pub t_stop: f64,
}

impl<T: Trajectory> Trajectory for HoldAfter<T> {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn eval(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        self.inner.eval(t.min(self.t_stop), q, qd, qdd);
        // From t_stop on (inclusive): at rest where the trajectory was.
        if t >= self.t_stop {
            qd.fill(0.0);
            qdd.fill(0.0);
        }
    }
    fn next_switch(&self, t0: f64, t1: f64) -> Option<f64> {
        let eps = 1e-9;
        if t0 + eps >= self.t_stop {
            return None;
        }
        let inner = self.inner.next_switch(t0, t1.min(self.t_stop)).filter(|s| *s < self.t_stop - eps);
        inner.or((self.t_stop < t1 - eps).then_some(self.t_stop))
    }
}
