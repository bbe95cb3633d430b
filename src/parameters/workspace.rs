//! The scratch space for building observation rows at one state (faer's explicit scratch
//! space): the dynamics workspace and the standard regressor the rows are selected from.

use crate::dynamics::Data;
use crate::model::Model;

/// Preallocated storage for [`ParameterModel::rows_into`](super::ParameterModel::rows_into).
#[derive(Debug, Clone)]
pub struct RowsWorkspace {
    pub(crate) data: Data,
    /// The standard regressor at the state (`n x Ns`, row-major).
    pub(crate) standard: Vec<f64>,
    /// The known parameters' torque at the state.
    pub(crate) known: Vec<f64>,
}

impl RowsWorkspace {
    pub fn new(model: &Model) -> RowsWorkspace {
        RowsWorkspace { data: Data::new(model), standard: vec![0.0; model.dof() * model.n_std()], known: vec![0.0; model.dof()] }
    }
    /// The known parameters' torque at the last state rows were built for (zero without any).
    pub fn known_torque(&self) -> &[f64] {
        &self.known
    }
    /// The dynamics workspace (for other kernels on the same model between row builds).
    pub fn data(&mut self) -> &mut Data {
        &mut self.data
    }
}
