//! Data files: tables of named columns (CSV) and joint trajectories.

mod table;
mod trajectory;

pub use table::Table;
pub use trajectory::JointTrajectory;
