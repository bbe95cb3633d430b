//! The mutable workspace beside an immutable model (Pinocchio's Model/Data split).

use crate::model::Model;
use crate::spatial::{BodyInertia, Placement, Twist, Wrench};
use nalgebra::{DMatrix, Vector3};

/// Preallocated storage for every dynamics algorithm of one model. Create it once with
/// [`Data::new`]; the algorithms then never allocate. Every kernel checks (in debug builds)
/// that the `Data` was built for the model it is given, as Pinocchio's `model.check(data)`.
///
/// Outputs: the kernels write into caller slices (`tau`, regressor rows, `qdd`); the inertia
/// matrix, which is a matrix, is left in [`Data::mass`].
#[derive(Debug, Clone)]
pub struct Data {
    /// The antecedent of every joint of the model this was built for.
    parents: Vec<Option<usize>>,
    /// Frame j in its antecedent's frame, at the current `q`.
    pub(crate) placement: Vec<Placement>,
    /// Angular velocity, angular acceleration, linear acceleration of the origin (gravity
    /// included as a base acceleration `-g`), all of link j in frame j.
    pub(crate) w: Vec<Vector3<f64>>,
    pub(crate) wd: Vec<Vector3<f64>>,
    pub(crate) a: Vec<Vector3<f64>>,
    /// Wrench transmitted through joint j, at origin j, in frame j.
    pub(crate) wrench: Vec<Wrench>,
    /// Unit twist of the current joint expressed at each descendant's origin (regressor).
    pub(crate) twist: Vec<Twist>,
    /// Composite rigid bodies at origin j, in frame j (CRBA).
    pub(crate) composite: Vec<BodyInertia>,
    /// Joint-space inertia matrix `M(q)` of the last [`mass_matrix`](super::mass_matrix) call.
    pub mass: DMatrix<f64>,
    /// Cholesky factor of `M(q)` (lower triangle) used by forward dynamics.
    pub(crate) chol: DMatrix<f64>,
    pub(crate) zeros: Vec<f64>,
    /// `sin q_j`, `cos q_j` at the last placements.
    pub(crate) sin: Vec<f64>,
    pub(crate) cos: Vec<f64>,
    /// The Coulomb term `c(qd_j)` of every joint at the last velocities.
    pub(crate) coulomb: Vec<f64>,
}

impl Data {
    pub fn new(model: &Model) -> Data {
        let n = model.dof();
        let z3 = Vector3::zeros();
        Data {
            parents: model.joints().iter().map(|j| j.parent).collect(),
            placement: vec![Placement::identity(); n],
            w: vec![z3; n],
            wd: vec![z3; n],
            a: vec![z3; n],
            wrench: vec![Wrench { force: z3, moment: z3 }; n],
            twist: vec![Twist { ang: z3, lin: z3 }; n],
            composite: vec![BodyInertia::zero(); n],
            mass: DMatrix::zeros(n, n),
            chol: DMatrix::zeros(n, n),
            zeros: vec![0.0; n],
            sin: vec![0.0; n],
            cos: vec![0.0; n],
            coulomb: vec![0.0; n],
        }
    }
    pub fn dof(&self) -> usize {
        self.parents.len()
    }

    /// Whether this workspace was built for `model` (same joint count and tree).
    pub fn fits(&self, model: &Model) -> bool {
        self.parents.len() == model.dof() && self.parents.iter().zip(model.joints()).all(|(p, j)| *p == j.parent)
    }

    /// Panics (in debug builds) when this workspace was built for another model.
    #[track_caller]
    #[inline]
    pub(crate) fn check(&self, model: &Model) {
        debug_assert!(self.fits(model), "a Data built for a model of {} joints used with `{}` ({} joints)", self.dof(), model.name, model.dof());
    }
}
