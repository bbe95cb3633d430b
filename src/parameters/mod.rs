//! The parameterisation: the vector `chi` that identification estimates, the controller
//! uses and the simulation compares against ([GJJ] eq. 6): the base parameters of the rigid
//! body (inertial parameters and rotor inertias, regrouped) and a per-joint friction model
//! and offset, ordered joint by joint. It serves IDIM-LS, the CTC and IDIM-ILIC alike.

mod structure;
mod workspace;

pub use structure::{Entry, RowsView};
pub use workspace::RowsWorkspace;

use crate::base::{BaseOptions, BaseParameters, ParameterSet};
use crate::dynamics::{regressor_into, Coulomb};
use crate::error::{Error, Result};
use crate::model::{params::idx, Model, N_STD};
use serde::{Deserialize, Serialize};

/// Friction model of every joint.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum FrictionModel {
    /// `Fv qd + Fc sign(qd)` (plus `OFF` when an offset is identified).
    Symmetric,
    /// `Fv+ qd O+ + Fc+ O+ + Fv- qd O- - Fc- O-`, `O± = (1 ± sign(qd)) / 2`.
    Asymmetric,
    /// No friction parameters.
    None,
}

/// What the parameter vector holds besides the rigid base parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParameterSpec {
    pub friction: FrictionModel,
    /// An offset per joint.
    pub offset: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Column {
    /// Index into the rigid base parameters.
    Rigid(usize),
    Fv(usize),
    Fc(usize),
    Off(usize),
    FvPos(usize),
    FcPos(usize),
    FvNeg(usize),
    FcNeg(usize),
}

/// Columns of the observation matrix and the names of the parameters they multiply.
#[derive(Debug, Clone)]
pub struct ParameterModel {
    n: usize,
    pub rigid: BaseParameters,
    pub friction: FrictionModel,
    pub offset: bool,
    columns: Vec<Column>,
    pub names: Vec<String>,
    /// The entries of the observation rows that can be non-zero at all, row by row.
    pub structure: Vec<Entry>,
}

impl ParameterModel {
    /// The parameterisation of `model` with the given friction model and offsets, base
    /// parameters by the default [`BaseOptions`].
    pub fn new(model: &Model, friction: FrictionModel, offset: bool) -> Result<ParameterModel> {
        Self::with_spec(model, &ParameterSpec { friction, offset }, &BaseOptions::default())
    }

    /// The parameterisation of `model` per `spec`, the rigid base parameters computed with
    /// `base` (its parameter set is the rigid one: inertial parameters and `Ia`).
    pub fn with_spec(model: &Model, spec: &ParameterSpec, base: &BaseOptions) -> Result<ParameterModel> {
        let rigid = BaseParameters::compute(model, &BaseOptions { set: ParameterSet::Rigid, ..*base })?;
        let n = model.dof();
        let mut columns = Vec::new();
        let mut names = Vec::new();
        for j in 0..n {
            for (i, &c) in rigid.independent.iter().enumerate() {
                if c / N_STD == j {
                    columns.push(Column::Rigid(i));
                    names.push(rigid.names[i].clone());
                }
            }
            let j1 = j + 1;
            match spec.friction {
                FrictionModel::Symmetric => {
                    columns.extend([Column::Fv(j), Column::Fc(j)]);
                    names.extend([format!("Fv{j1}"), format!("Fc{j1}")]);
                }
                FrictionModel::Asymmetric => {
                    columns.extend([Column::FvPos(j), Column::FcPos(j), Column::FvNeg(j), Column::FcNeg(j)]);
                    names.extend([format!("Fv{j1}+"), format!("Fc{j1}+"), format!("Fv{j1}-"), format!("Fc{j1}-")]);
                }
                FrictionModel::None => {}
            }
            if spec.offset {
                columns.push(Column::Off(j));
                names.push(format!("OFF{j1}"));
            }
        }
        let structure = Self::structure_of(model, &rigid, &columns);
        Ok(ParameterModel { n, rigid, friction: spec.friction, offset: spec.offset, columns, names, structure })
    }

    /// The joint whose link or drive a column belongs to.
    fn owner(rigid: &BaseParameters, col: &Column) -> usize {
        match *col {
            Column::Rigid(i) => rigid.independent[i] / N_STD,
            Column::Fv(j) | Column::Fc(j) | Column::Off(j) | Column::FvPos(j) | Column::FcPos(j) | Column::FvNeg(j) | Column::FcNeg(j) => j,
        }
    }

    /// Structural non-zeros from the tree: the torque of joint `i` sees the inertial
    /// parameters of `i` and of its descendants, and the drive terms of `i` only.
    fn structure_of(model: &Model, rigid: &BaseParameters, columns: &[Column]) -> Vec<Entry> {
        let mut entries = Vec::new();
        for i in 0..model.dof() {
            for (c, col) in columns.iter().enumerate() {
                let j = Self::owner(rigid, col);
                let inertial = matches!(col, Column::Rigid(k) if rigid.independent[*k] % N_STD < crate::model::N_INERTIAL);
                if j == i || (inertial && model.descendants(i).contains(&j)) {
                    entries.push(Entry { row: i, col: c });
                }
            }
        }
        entries
    }

    /// Number of identified parameters.
    pub fn len(&self) -> usize {
        self.columns.len()
    }
    pub fn is_empty(&self) -> bool {
        self.columns.is_empty()
    }

    /// A workspace for [`rows_into`](Self::rows_into) on `model`.
    pub fn workspace(&self, model: &Model) -> RowsWorkspace {
        RowsWorkspace::new(model)
    }

    /// Observation rows at one state, row-major `n x len()`, Coulomb per `coulomb` (the
    /// asymmetric columns always use `sign`). Allocates nothing.
    #[allow(clippy::too_many_arguments)]
    pub fn rows_into(&self, model: &Model, ws: &mut RowsWorkspace, q: &[f64], qd: &[f64], qdd: &[f64], coulomb: Coulomb, out: &mut [f64]) {
        let (n, p) = (self.n, self.columns.len());
        regressor_into(model, &mut ws.data, q, qd, qdd, coulomb, &mut ws.standard);
        let std_rows = RowsView::new(&ws.standard, N_STD * n);
        out.fill(0.0);
        let sign = |j: usize| Coulomb::Sign.eval(qd[j]);
        for (c, col) in self.columns.iter().enumerate() {
            let pos = |j: usize| 0.5 * (1.0 + sign(j));
            let neg = |j: usize| 0.5 * (1.0 - sign(j));
            match *col {
                Column::Rigid(i) => {
                    let sc = self.rigid.independent[i];
                    for r in 0..n {
                        out[r * p + c] = std_rows.get(Entry { row: r, col: sc });
                    }
                }
                Column::Fv(j) => out[j * p + c] = qd[j],
                Column::Fc(j) => out[j * p + c] = coulomb.eval(qd[j]),
                Column::Off(j) => out[j * p + c] = 1.0,
                Column::FvPos(j) => out[j * p + c] = qd[j] * pos(j),
                Column::FcPos(j) => out[j * p + c] = sign(j) * pos(j),
                Column::FvNeg(j) => out[j * p + c] = qd[j] * neg(j),
                Column::FcNeg(j) => out[j * p + c] = sign(j) * neg(j),
            }
        }
    }

    /// The true values of these parameters for a model (its base and friction values).
    pub fn values_of(&self, model: &Model) -> Vec<f64> {
        let chi = model.standard_parameters();
        let base = self.rigid.base_values(&chi);
        let p = |j: usize, k: usize| model.joint(j).params.0[k];
        self.columns
            .iter()
            .map(|col| match *col {
                Column::Rigid(i) => base[i],
                Column::Fv(j) | Column::FvPos(j) | Column::FvNeg(j) => p(j, idx::FV),
                Column::Fc(j) | Column::FcPos(j) | Column::FcNeg(j) => p(j, idx::FC),
                Column::Off(j) => p(j, idx::OFF),
            })
            .collect()
    }

    /// A model carrying identified values: base values on the base columns (regrouped
    /// parameters zero), friction and offset per joint. Asymmetric friction does not fit the
    /// model format and is refused.
    pub fn to_model(&self, model: &Model, values: &[f64]) -> Result<Model> {
        if self.friction == FrictionModel::Asymmetric {
            return Err(Error::setting(
                "estimation.friction",
                "asymmetric friction (Fv+, Fc+, Fv-, Fc-) cannot be written to a model file; use `symmetric`",
            ));
        }
        let mut rigid = vec![0.0; self.rigid.rank()];
        let mut chi = vec![0.0; model.n_std()];
        for (col, v) in self.columns.iter().zip(values) {
            match *col {
                Column::Rigid(i) => rigid[i] = *v,
                Column::Fv(j) => chi[j * N_STD + idx::FV] = *v,
                Column::Fc(j) => chi[j * N_STD + idx::FC] = *v,
                Column::Off(j) => chi[j * N_STD + idx::OFF] = *v,
                _ => unreachable!("asymmetric columns refused above"),
            }
        }
        let std_rigid = self.rigid.standard_from_base(&rigid);
        for (c, v) in std_rigid.iter().enumerate() {
            if c % N_STD <= idx::IA {
                chi[c] = *v;
            }
        }
        model.with_standard_parameters(&chi)
    }
}
