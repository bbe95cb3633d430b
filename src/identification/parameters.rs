//! The identified parameter vector: base parameters of the rigid body (inertial + rotor,
//! eq. 6) and a per-joint friction model, ordered joint by joint.

use super::config::FrictionModel;
use crate::base::{BaseOptions, BaseParameters, ParameterSet};
use crate::dynamics::{regressor_into, Coulomb, Data};
use crate::error::{Error, Result};
use crate::model::{params::idx, Model, N_STD};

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
    std_buf_len: usize,
    /// `(row, column)` pairs of the observation rows that can be non-zero at all (a joint's
    /// torque depends only on the parameters of its subtree), as indices `row * len + col`.
    pub structure: Vec<usize>,
}

impl ParameterModel {
    pub fn new(model: &Model, friction: FrictionModel, offset: bool) -> Result<ParameterModel> {
        let rigid = BaseParameters::compute(
            model,
            &BaseOptions { set: ParameterSet::Rigid, ..Default::default() },
        )?;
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
            match friction {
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
            if offset {
                columns.push(Column::Off(j));
                names.push(format!("OFF{j1}"));
            }
        }
        let mut pm = ParameterModel { n, rigid, friction, offset, columns, names, std_buf_len: n * N_STD * n, structure: Vec::new() };
        // Structural non-zeros: an entry non-zero at a random state is non-zero almost
        // everywhere; structural zeros are zero at every state. Both signs of every velocity
        // are probed, for the sign-dependent (asymmetric friction) columns.
        let mut data = Data::new(model);
        let mut scratch = vec![0.0; pm.std_buf_len];
        let p = pm.len();
        let mut rows = vec![0.0; n * p];
        let mut any = vec![false; n * p];
        for s in 0..4 {
            let mut st: Vec<f64> = (0..3 * n).map(|k| ((k * 7 + s * 13 + 1) as f64 * 0.7548).sin() * 1.3 + 0.1).collect();
            let sign = if s % 2 == 0 { 1.0 } else { -1.0 };
            st[n..2 * n].iter_mut().for_each(|v| *v = sign * (v.abs() + 0.1));
            pm.rows_into(model, &mut data, &mut scratch, &st[..n], &st[n..2 * n], &st[2 * n..], Coulomb::Sign, &mut rows);
            for (a, v) in any.iter_mut().zip(&rows) {
                *a |= *v != 0.0;
            }
        }
        pm.structure = (0..n * p).filter(|&i| any[i]).collect();
        Ok(pm)
    }

    /// Number of identified parameters.
    pub fn len(&self) -> usize {
        self.columns.len()
    }
    pub fn is_empty(&self) -> bool {
        self.columns.is_empty()
    }
    /// Length of the scratch buffer [`rows_into`](Self::rows_into) needs.
    pub fn scratch_len(&self) -> usize {
        self.std_buf_len
    }

    /// Observation rows at one state, row-major `n x len()`, Coulomb per `coulomb` (the
    /// asymmetric columns always use `sign`). Allocates nothing.
    #[allow(clippy::too_many_arguments)]
    pub fn rows_into(
        &self,
        model: &Model,
        data: &mut Data,
        scratch: &mut [f64],
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        coulomb: Coulomb,
        out: &mut [f64],
    ) {
        let (n, p) = (self.n, self.columns.len());
        regressor_into(model, data, q, qd, qdd, coulomb, scratch);
        let ns = N_STD * n;
        out.fill(0.0);
        for (c, col) in self.columns.iter().enumerate() {
            let sign = |j: usize| Coulomb::Sign.eval(qd[j]);
            let pos = |j: usize| 0.5 * (1.0 + sign(j));
            let neg = |j: usize| 0.5 * (1.0 - sign(j));
            match *col {
                Column::Rigid(i) => {
                    let sc = self.rigid.independent[i];
                    for r in 0..n {
                        out[r * p + c] = scratch[r * ns + sc];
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
