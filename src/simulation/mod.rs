//! Closed-loop simulation ([GJJ] sections IV, VI-A to VI-D): reference trajectory,
//! controller, drive (gain, saturation), sensors (encoder quantization, noise) and the plant.

pub mod closed_loop;
mod plant;
mod robot;
mod run;
pub mod scenario;
mod sensors;

pub use closed_loop::{ClosedLoop, ClosedLoopSpec, SimulatedStates};
pub use plant::{Integrator, Plant, PlantFriction};
pub use robot::SimulatedRobot;
pub use run::{simulate, SimLog, Simulation};
pub use scenario::{initial_parameters, Event, Scenario};
pub use sensors::{SensorModel, Sensors};
