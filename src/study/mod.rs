//! Benchmarks of the identification methods on simulated closed loops.
//!
//! - [`montecarlo`]: BIRDy's Monte-Carlo protocol (Leboutet, Roux, Janot et al., "Inertial
//!   Parameter Identification in Robotics: A Survey", Applied Sciences 2021): noisy datasets
//!   of one closed loop at several noise levels, every method on each, figures of merit.

pub mod montecarlo;
mod merit;
mod starts;

pub use merit::{MethodSummary, RunResult};
pub use montecarlo::{run, LevelSummary, Study, StudyMethod, StudyTorque};
