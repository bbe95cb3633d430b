//! Reports: plots of identification and simulation results.

use crate::error::Result;
use crate::identification::Identification;
use std::path::Path;

/// Measured and estimated torque and their difference, one panel per joint.
pub fn plot_identification(path: &Path, id: &Identification, n: usize) -> Result<()> {
    let _ = (path, id, n);
    Err(crate::Error::setting("--plot", "plots are not available yet"))
}
