//! Closed-loop simulation (paper sections IV, VI-A to VI-D): reference trajectory,
//! controller, drive (gain, saturation), sensors (encoder quantization, noise) and the plant.

mod plant;
pub mod scenario;
mod run;

pub use plant::{Plant, PlantFriction};
pub use run::{build_trajectory, initial_parameters, simulate, SimLog, Simulation};
pub use scenario::Scenario;
