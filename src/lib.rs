//! # idim
//!
//! Dynamic identification and computed-torque control of serial robots, after Gautier,
//! Jubien and Janot, *Iterative Learning Identification and Computed Torque Control of
//! Robots* (IDIM-ILIC), with the classic offline IDIM-LS beside it.
//!
//! The modules follow the method: [`model`] (robots in Khalil's MDH frames), [`dynamics`]
//! (Newton-Euler inverse dynamic model, regressor, inertia matrix, direct dynamics),
//! [`base`] (base parameters by numerical QR), [`io`] (data files).

pub mod base;
pub mod cli;
pub mod control;
pub mod dynamics;
pub mod error;
pub mod identification;
pub mod ilic;
pub mod io;
pub mod model;
pub mod report;
pub mod signal;
pub mod simulation;
pub mod trajectory;

pub use error::{Error, Result};
