//! Data files: tables of named columns (CSV) and joint trajectories.

pub mod mat;
mod table;
mod trajectory;

pub use mat::{MatFile, MatVar};
pub use table::Table;
pub use trajectory::JointTrajectory;
