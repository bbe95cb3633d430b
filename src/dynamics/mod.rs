//! Inverse and direct dynamic models (paper section II, eq. 1-2), computed by
//! Newton-Euler recursions in Khalil's MDH frames.
//!
//! Each algorithm is a free function over an immutable [`Model`](crate::model::Model) and a
//! mutable [`Data`] workspace that holds every intermediate quantity, so that evaluating the
//! torque, the regressor or the mass matrix into caller-provided buffers allocates nothing.

mod adjoint;
mod batch;
mod crba;
mod data;
mod energy;
mod forward;
mod friction;
mod kinematics;
mod mass_times;
mod regressor;
mod regressor_lanes;
mod rnea;
mod tangent;

pub use adjoint::{regressor_adjoint_prepared, AdjointData};
pub use batch::{forward_dynamics_batch, mass_matrix_batch, regressor_batch, rnea_batch, thread_count};
pub use crba::mass_matrix;
pub use data::Data;
pub use energy::{energy, frame_poses};
pub use forward::{forward_dynamics, nonlinear_effects};
pub use friction::Coulomb;
pub use mass_times::mass_times;
pub use regressor::{regressor, regressor_into};
pub use rnea::{gravity_torque, rnea};
pub use tangent::{prepare_tangent, regressor_tangent_into, regressor_tangent_prepared, TangentData};
