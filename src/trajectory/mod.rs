//! Reference trajectories `q_r, qd_r, qdd_r`, noise-free and analytic (paper section V-A:
//! the IDIM-ILIC regressor is built from them). Evaluating allocates nothing.

mod fourier;
mod sampled;
mod trapezoidal;

pub use fourier::Fourier;
pub use sampled::Sampled;
pub use trapezoidal::{Move, Trapezoidal};

/// A joint-space reference trajectory.
pub trait Trajectory {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Position, velocity and acceleration at time `t` into the three buffers.
    fn eval(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]);
    /// The period, if the trajectory repeats.
    fn period(&self) -> Option<f64> {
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
}
