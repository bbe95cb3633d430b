//! The mutable workspace beside an immutable model (Pinocchio's Model/Data split).

use crate::model::Model;
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Preallocated storage for every dynamics algorithm of one model. Create it once with
/// [`Data::new`]; the algorithms then never allocate.
#[derive(Debug, Clone)]
pub struct Data {
    pub(crate) n: usize,
    /// Rotation of frame j in its antecedent's frame, at the current `q`.
    pub(crate) rot: Vec<Matrix3<f64>>,
    /// Origin of frame j in its antecedent's frame, at the current `q`.
    pub(crate) pos: Vec<Vector3<f64>>,
    /// Angular velocity, angular acceleration, linear acceleration of the origin (gravity
    /// included as a base acceleration `-g`), all of link j in frame j.
    pub(crate) w: Vec<Vector3<f64>>,
    pub(crate) wd: Vec<Vector3<f64>>,
    pub(crate) a: Vec<Vector3<f64>>,
    /// Force and moment transmitted through joint j, at origin j, in frame j.
    pub(crate) f: Vec<Vector3<f64>>,
    pub(crate) m: Vec<Vector3<f64>>,
    /// Unit twist of the current joint expressed at each descendant's origin (regressor).
    pub(crate) tw_u: Vec<Vector3<f64>>,
    pub(crate) tw_v: Vec<Vector3<f64>>,
    /// Composite rigid body parameters at origin j, in frame j (CRBA).
    pub(crate) comp_j: Vec<Matrix3<f64>>,
    pub(crate) comp_ms: Vec<Vector3<f64>>,
    pub(crate) comp_m: Vec<f64>,
    /// Joint-space inertia matrix `M(q)` of the last [`mass_matrix`](super::mass_matrix) call.
    pub mass: DMatrix<f64>,
    /// Cholesky factor of `M(q)` (lower triangle) used by forward dynamics.
    pub(crate) chol: DMatrix<f64>,
    pub(crate) zeros: Vec<f64>,
}

impl Data {
    pub fn new(model: &Model) -> Data {
        let n = model.dof();
        let z3 = Vector3::zeros();
        Data {
            n,
            rot: vec![Matrix3::identity(); n],
            pos: vec![z3; n],
            w: vec![z3; n],
            wd: vec![z3; n],
            a: vec![z3; n],
            f: vec![z3; n],
            m: vec![z3; n],
            tw_u: vec![z3; n],
            tw_v: vec![z3; n],
            comp_j: vec![Matrix3::zeros(); n],
            comp_ms: vec![z3; n],
            comp_m: vec![0.0; n],
            mass: DMatrix::zeros(n, n),
            chol: DMatrix::zeros(n, n),
            zeros: vec![0.0; n],
        }
    }
    pub fn dof(&self) -> usize {
        self.n
    }
}
