//! # idim
//!
//! Dynamic identification and computed-torque control of robots: IDIM-ILIC [GJJ] and the
//! offline IDIM-LS beside it.
//!
//! ## Module map (the method, in order)
//! - [`spatial`]: placements, twists, wrenches, the 10 inertial parameters of a body.
//! - [`model`]: robots as trees of joints (Khalil's MDH frames, [KD] ch. 3), their standard
//!   parameters ([GJJ] eq. 3), files and built-in examples ([`model::ModelSource`]).
//! - [`dynamics`]: the inverse dynamic model and its regressor ([GJJ] eq. 1-2), the inertia
//!   matrix, the direct dynamic model, by Newton-Euler ([KD] ch. 9); one algorithm per file.
//! - [`linalg`]: the rank-revealing QR, least squares from triangular factors, Cholesky.
//! - [`base`]: base parameters and their regrouping ([GJJ] eq. 6).
//! - [`parameters`]: the identified vector `chi`: rigid base parameters, friction, offsets.
//! - [`signal`]: filtering, differentiation, decimation ([GJJ] section III).
//! - [`io`]: CSV and MAT-files.
//! - [`identification`]: IDIM-LS ([GJJ] eq. 4-10).
//! - [`trajectory`], [`control`] (CTC, [GJJ] eq. 11-16), [`simulation`]: the closed loop.
//! - [`ilic`]: IDIM-ILIC ([GJJ] section V, eq. 17-28).
//! - [`study`]: benchmarks of the methods (BIRDy's Monte-Carlo protocol).
//! - [`report`]: plots.
//!
//! The command line is the binary's (`src/main.rs`, `src/cli/`); the library never parses a
//! flag.
//!
//! ## References
//! - **[GJJ]** M. Gautier, A. Jubien, A. Janot, "Iterative Learning Identification and
//!   Computed Torque Control of Robots", IEEE/RSJ International Conference on Intelligent
//!   Robots and Systems (IROS), 2013. Equation numbers in this crate's documentation are the
//!   paper's.
//! - **[KD]** W. Khalil, E. Dombre, *Modeling, Identification and Control of Robots*,
//!   Hermes Penton, 2002.
//! - **[WKS]** P. M. Wensing, S. Kim, J.-J. E. Slotine, "Linear Matrix Inequalities for
//!   Physically Consistent Inertial Parameter Identification: A Statistical Perspective on the
//!   Mass Distribution", IEEE Robotics and Automation Letters 3(1), 2018.
//! - **[LW]** T. Lee, P. M. Wensing, F. C. Park, "Geometric Robot Dynamic Identification: A
//!   Convex Programming Approach", IEEE Transactions on Robotics 36(2), 2020 (the entropic
//!   divergence of pseudo-inertias used as the consistency regulariser).
//! - **[JGB]** A. Janot, M. Gautier, M. Brunot, "Data Set and Reference Models of EMPS",
//!   Nonlinear System Identification Benchmarks, 2019 (the EMPS data and MATLAB results).

pub mod base;
pub mod consistency;
pub mod control;
pub mod dynamics;
pub mod error;
pub mod excite;
#[doc(hidden)]
pub mod fuzzing;
pub mod identification;
pub mod ilic;
pub mod io;
pub mod linalg;
pub mod model;
pub mod parallel;
pub mod parameters;
pub mod report;
pub mod signal;
pub mod simd;
pub mod simulation;
pub mod spatial;
pub mod study;
pub mod trajectory;

pub use error::{Error, Result};
