//! Controllers (paper section IV): Computed Torque Control on base parameters, the EMPS
//! benchmark's cascade controller, and a joint PD without feed-forward (BIRDy's benchmark).
//! Each outputs a joint torque per control period and allocates nothing per step.

mod cascade;
mod ctc;
mod mean_command;
mod pd;

pub use cascade::Cascade;
pub use ctc::{Ctc, EdotMode};
pub use mean_command::pd_mean_command;
pub use pd::Pd;

/// A discrete-time joint controller running at a fixed period.
pub trait Controller {
    /// Torque command for measured positions `q` and the reference at the current sample.
    fn command(&mut self, q: &[f64], qr: &[f64], qdr: &[f64], qddr: &[f64], tau: &mut [f64]);
}

impl<C: Controller + ?Sized> Controller for Box<C> {
    fn command(&mut self, q: &[f64], qr: &[f64], qdr: &[f64], qddr: &[f64], tau: &mut [f64]) {
        (**self).command(q, qr, qdr, qddr, tau)
    }
}
