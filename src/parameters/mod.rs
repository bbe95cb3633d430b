//! The parameterisation: the vector `chi` that identification estimates, the controller
//! uses and the simulation compares against ([GJJ] eq. 6): the base parameters of the rigid
//! body (inertial parameters and rotor inertias, regrouped), a per-joint friction model and
//! offset, and the drive terms of coupled motors, ordered joint by joint. Which drive terms
//! enter, and which standard parameters are known beforehand, is the user's choice
//! ([`ParameterSpec`]). It serves IDIM-LS, the CTC and IDIM-ILIC alike.

mod map;
mod spec;
mod structure;
mod workspace;

pub use map::Carrier;
pub use spec::{DriveOverride, DriveTerms, FrictionModel, ParameterSpec};
pub use structure::{Entry, RowsView};
pub use workspace::RowsWorkspace;

use crate::base::{BaseOptions, BaseParameters, ParameterSet};
use crate::dynamics::{regressor_into, Coulomb};
use crate::error::{Error, Result};
use crate::model::{params::idx, Model, N_INERTIAL, N_STD};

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
    /// A coupled motor's viscous and Coulomb friction (index into the coupled motors).
    MotorFv(usize),
    MotorFc(usize),
}

impl Column {
    /// The joint of a per-joint drive column (friction or offset).
    fn joint(self) -> Option<usize> {
        match self {
            Column::Fv(j) | Column::Fc(j) | Column::Off(j) | Column::FvPos(j) | Column::FcPos(j) | Column::FvNeg(j) | Column::FcNeg(j) => Some(j),
            Column::Rigid(_) | Column::MotorFv(_) | Column::MotorFc(_) => None,
        }
    }

    /// A per-joint drive column's entry at velocity `qd` (`coulomb`: the smooth or sign
    /// Coulomb term of the symmetric column at the joint's velocity); zero for the others.
    /// The asymmetric columns always use `sign`.
    fn of_velocity(self, qd: &[f64], coulomb: impl FnOnce() -> f64) -> f64 {
        let sign = |j: usize| Coulomb::Sign.eval(qd[j]);
        let pos = |j: usize| 0.5 * (1.0 + sign(j));
        let neg = |j: usize| 0.5 * (1.0 - sign(j));
        match self {
            Column::Fv(j) => qd[j],
            Column::Fc(_) => coulomb(),
            Column::Off(_) => 1.0,
            Column::FvPos(j) => qd[j] * pos(j),
            Column::FcPos(j) => sign(j) * pos(j),
            Column::FvNeg(j) => qd[j] * neg(j),
            Column::FcNeg(j) => sign(j) * neg(j),
            Column::Rigid(_) | Column::MotorFv(_) | Column::MotorFc(_) => 0.0,
        }
    }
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
    /// Known standard parameters (column, value): not identified, their torque subtracted.
    known: Vec<(usize, f64)>,
    /// The joints each coupled motor turns with, and their coefficients.
    motors: Vec<Vec<(usize, f64)>>,
    /// How [`rows_from_standard`](Self::rows_from_standard) fills the rows: the entries
    /// copied from the standard regressor (offset in the rows, offset in the standard
    /// regressor), over the structural entries only; and the columns computed from `qd`.
    copies: Vec<(usize, usize)>,
    computed: Vec<(usize, Column)>,
    /// The entries of the columns that are functions of the joint velocities alone
    /// (friction and offsets, a coupled motor's with its coefficient), for
    /// [`velocity_rows_into`](Self::velocity_rows_into).
    velocity: Vec<(usize, Column, f64)>,
}

impl ParameterModel {
    /// The parameterisation of `model` with the given friction model and offsets, base
    /// parameters by the default [`BaseOptions`].
    pub fn new(model: &Model, friction: FrictionModel, offset: bool) -> Result<ParameterModel> {
        Self::with_spec(model, &ParameterSpec::new(friction, offset), &BaseOptions::default())
    }

    /// The parameterisation of `model` per `spec`, the rigid base parameters (inertial
    /// parameters, the chosen rotor inertias, coupled motors' `Iam`, known ones left out)
    /// computed with `base`.
    pub fn with_spec(model: &Model, spec: &ParameterSpec, base: &BaseOptions) -> Result<ParameterModel> {
        let n = model.dof();
        let known = spec.known_columns(model)?;
        let drive: Vec<DriveTerms> = (0..n).map(|j| spec.drive_of(j)).collect();
        let is_known = |c: usize| known.iter().any(|(k, _)| *k == c);
        let motors: Vec<Vec<(usize, f64)>> = model.coupled_motors().iter().map(|m| m.coefficients.clone()).collect();
        let motor_row = |k: usize| model.coupled_motors()[k].motor;
        let candidates: Vec<usize> = (0..model.n_std())
            .filter(|&c| ParameterSet::Rigid.includes(model, c) && !is_known(c))
            .filter(|&c| {
                let (j, ia) = if c < N_STD * n { (c / N_STD, c % N_STD == idx::IA) } else { (motor_row((c - N_STD * n) / 3), true) };
                !ia || drive[j].ia
            })
            .collect();
        let rigid = BaseParameters::compute_on(model, &BaseOptions { set: ParameterSet::Rigid, ..*base }, &candidates)?;
        let mut columns = Vec::new();
        let mut names = Vec::new();
        for j in 0..n {
            for (i, &c) in rigid.independent.iter().enumerate() {
                let owner = if c < N_STD * n { c / N_STD } else { motor_row((c - N_STD * n) / 3) };
                if owner == j {
                    columns.push(Column::Rigid(i));
                    names.push(rigid.names[i].clone());
                }
            }
            let std = |k: usize| N_STD * j + k;
            let j1 = j + 1;
            let mut push = |col: Column, name: String| {
                columns.push(col);
                names.push(name);
            };
            match spec.friction {
                FrictionModel::Symmetric => {
                    if drive[j].fv && !is_known(std(idx::FV)) {
                        push(Column::Fv(j), format!("Fv{j1}"));
                    }
                    if drive[j].fc && !is_known(std(idx::FC)) {
                        push(Column::Fc(j), format!("Fc{j1}"));
                    }
                }
                FrictionModel::Asymmetric => {
                    // The published order of the asymmetric model: Fv+, Fc+, Fv-, Fc-.
                    for (sign, pos, neg) in [("+", Column::FvPos(j), Column::FcPos(j)), ("-", Column::FvNeg(j), Column::FcNeg(j))] {
                        if drive[j].fv {
                            push(pos, format!("Fv{j1}{sign}"));
                        }
                        if drive[j].fc {
                            push(neg, format!("Fc{j1}{sign}"));
                        }
                    }
                }
                FrictionModel::None => {}
            }
            if drive[j].off && !is_known(std(idx::OFF)) {
                push(Column::Off(j), format!("OFF{j1}"));
            }
            for (k, m) in model.coupled_motors().iter().enumerate().filter(|(_, m)| m.motor == j) {
                let c = N_STD * n + 3 * k;
                if drive[j].fv && spec.friction != FrictionModel::None && !is_known(c + 1) {
                    push(Column::MotorFv(k), format!("Fvm{}", m.motor + 1));
                }
                if drive[j].fc && spec.friction != FrictionModel::None && !is_known(c + 2) {
                    push(Column::MotorFc(k), format!("Fcm{}", m.motor + 1));
                }
            }
        }
        let offset = drive.iter().any(|d| d.off);
        let mut pm = ParameterModel { n, rigid, friction: spec.friction, offset, columns, names, structure: Vec::new(), known, motors, copies: Vec::new(), computed: Vec::new(), velocity: Vec::new() };
        pm.structure = pm.structure_of(model);
        (pm.copies, pm.computed) = pm.rows_plan(model);
        pm.velocity = pm.velocity_plan();
        Ok(pm)
    }

    /// The joints whose torque a column can reach: the owner's inertial parameters reach
    /// it and its ancestors, drive terms the owner only, a coupled motor's terms the joints it
    /// turns with.
    fn rows_of(&self, model: &Model, col: &Column) -> Vec<usize> {
        let n = self.n;
        let ancestors_and = |j: usize| (0..n).filter(|&i| i == j || model.descendants(i).contains(&j)).collect::<Vec<_>>();
        let motor_rows = |k: usize| self.motors[k].iter().map(|(j, _)| *j).collect::<Vec<_>>();
        match *col {
            Column::Rigid(i) => {
                let c = self.rigid.independent[i];
                if c >= N_STD * n {
                    motor_rows((c - N_STD * n) / 3)
                } else if c % N_STD < N_INERTIAL {
                    ancestors_and(c / N_STD)
                } else {
                    vec![c / N_STD]
                }
            }
            Column::MotorFv(k) | Column::MotorFc(k) => motor_rows(k),
            Column::Fv(j) | Column::Fc(j) | Column::Off(j) | Column::FvPos(j) | Column::FcPos(j) | Column::FvNeg(j) | Column::FcNeg(j) => vec![j],
        }
    }

    /// Structural non-zeros from the tree, row by row.
    fn structure_of(&self, model: &Model) -> Vec<Entry> {
        let rows: Vec<Vec<usize>> = self.columns.iter().map(|c| self.rows_of(model, c)).collect();
        let mut entries = Vec::new();
        for i in 0..self.n {
            for (c, r) in rows.iter().enumerate() {
                if r.contains(&i) {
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
    /// Whether a Coulomb friction term is identified (a velocity dead band then matters).
    pub fn has_coulomb(&self) -> bool {
        self.columns.iter().any(|c| matches!(c, Column::Fc(_) | Column::FcPos(_) | Column::FcNeg(_) | Column::MotorFc(_)))
    }
    /// The known standard parameters `(column, value)`.
    pub fn known(&self) -> &[(usize, f64)] {
        &self.known
    }

    /// A workspace for [`rows_into`](Self::rows_into) on `model`.
    pub fn workspace(&self, model: &Model) -> RowsWorkspace {
        RowsWorkspace::new(model)
    }

    /// Observation rows at one state, row-major `n x len()`, Coulomb per `coulomb` (the
    /// asymmetric columns always use `sign`); the known parameters' torque is left in
    /// [`RowsWorkspace::known_torque`]. Allocates nothing.
    #[allow(clippy::too_many_arguments)]
    pub fn rows_into(&self, model: &Model, ws: &mut RowsWorkspace, q: &[f64], qd: &[f64], qdd: &[f64], coulomb: Coulomb, out: &mut [f64]) {
        regressor_into(model, &mut ws.data, q, qd, qdd, coulomb, &mut ws.standard);
        self.rows_from_standard(model, &ws.standard, qd, &mut ws.known, out);
    }

    /// The copies and computed columns of [`rows_from_standard`](Self::rows_from_standard).
    fn rows_plan(&self, model: &Model) -> (Vec<(usize, usize)>, Vec<(usize, Column)>) {
        let (n, p, ns) = (self.n, self.columns.len(), model.n_std());
        let standard_column = |col: &Column| match *col {
            Column::Rigid(i) => Some(self.rigid.independent[i]),
            Column::MotorFv(k) => Some(N_STD * n + 3 * k + 1),
            Column::MotorFc(k) => Some(N_STD * n + 3 * k + 2),
            _ => None,
        };
        let copies = self.structure.iter().filter_map(|e| standard_column(&self.columns[e.col]).map(|sc| (e.row * p + e.col, e.row * ns + sc))).collect();
        let computed = self.columns.iter().enumerate().filter(|(_, col)| standard_column(col).is_none()).map(|(c, col)| (c, *col)).collect();
        (copies, computed)
    }

    /// [`rows_into`](Self::rows_into) from the state's standard regressor `standard`
    /// (`n x Ns`, computed with the same `coulomb`), as a batch of states provides it; the
    /// known parameters' torque goes to `known` (`n`).
    pub fn rows_from_standard(&self, model: &Model, standard: &[f64], qd: &[f64], known: &mut [f64], out: &mut [f64]) {
        let (n, p) = (self.n, self.columns.len());
        let std_rows = RowsView::new(standard, model.n_std());
        assert!(standard.len() == n * model.n_std() && out.len() == n * p && qd.len() == n, "rows_from_standard: slice lengths do not fit the model");
        out.fill(0.0);
        // The entries outside the structure are zero in the standard regressor too.
        for &(o, s) in &self.copies {
            out[o] = standard[s];
        }
        for &(c, col) in &self.computed {
            if let Some(j) = col.joint() {
                // Fc: the standard regressor's own entry, the same value with one atan fewer.
                out[j * p + c] = col.of_velocity(qd, || std_rows.get(Entry { row: j, col: N_STD * j + idx::FC }));
            }
        }
        if !self.known.is_empty() {
            for (r, k) in known.iter_mut().enumerate().take(n) {
                *k = self.known.iter().map(|(c, v)| std_rows.get(Entry { row: r, col: *c }) * v).sum();
            }
        }
    }

    /// The entries of the rows at velocity `qd` whose columns are functions of the joint
    /// velocities alone (viscous and Coulomb friction, offsets, a coupled motor's friction),
    /// the same values as [`rows_into`](Self::rows_into) writes there; every other entry of
    /// `out` is left as it is. Costs no kinematics: a quadrature over a hold evaluates these
    /// at points where it interpolates the rest. Allocates nothing.
    pub fn velocity_rows_into(&self, model: &Model, ws: &mut RowsWorkspace, qd: &[f64], coulomb: Coulomb, out: &mut [f64]) {
        let (n, p) = (self.n, self.columns.len());
        assert!(qd.len() == n && out.len() == n * p, "velocity_rows_into: slice lengths do not fit the model");
        let coul = &mut ws.data.coulomb;
        coulomb.eval_into(qd, coul);
        for &(o, col, coef) in &self.velocity {
            out[o] = match col {
                Column::MotorFv(k) => coef * model.coupled_motors()[k].velocity(qd),
                Column::MotorFc(k) => coef * coulomb.eval(model.coupled_motors()[k].velocity(qd)),
                _ => col.of_velocity(qd, || col.joint().map_or(0.0, |j| coul[j])),
            };
        }
    }

    /// The offsets in the rows (`row p + column`) that
    /// [`velocity_rows_into`](Self::velocity_rows_into) writes.
    pub fn velocity_entries(&self) -> impl Iterator<Item = usize> + '_ {
        self.velocity.iter().map(|(o, _, _)| *o)
    }

    /// The entries of [`velocity_rows_into`](Self::velocity_rows_into): (offset in the rows,
    /// column, a coupled motor's coefficient in that row).
    fn velocity_plan(&self) -> Vec<(usize, Column, f64)> {
        let p = self.columns.len();
        let mut plan = Vec::new();
        for (c, &col) in self.columns.iter().enumerate() {
            match col {
                Column::Rigid(_) => {}
                Column::MotorFv(k) | Column::MotorFc(k) => plan.extend(self.motors[k].iter().map(|&(j, coef)| (j * p + c, col, coef))),
                _ => plan.extend(col.joint().map(|j| (j * p + c, col, 1.0))),
            }
        }
        plan
    }

    /// The true values of these parameters for a model (its base and friction values).
    pub fn values_of(&self, model: &Model) -> Vec<f64> {
        let chi = model.standard_parameters();
        let base = self.rigid.base_values(&chi);
        let n = self.n;
        let p = |j: usize, k: usize| model.joint(j).params.0[k];
        self.columns
            .iter()
            .map(|col| match *col {
                Column::Rigid(i) => base[i],
                Column::Fv(j) | Column::FvPos(j) | Column::FvNeg(j) => p(j, idx::FV),
                Column::Fc(j) | Column::FcPos(j) | Column::FcNeg(j) => p(j, idx::FC),
                Column::Off(j) => p(j, idx::OFF),
                Column::MotorFv(k) => chi[N_STD * n + 3 * k + 1],
                Column::MotorFc(k) => chi[N_STD * n + 3 * k + 2],
            })
            .collect()
    }

    /// Standard parameters that reproduce `values` (`W_st chi_st = W chi`): friction, offsets
    /// and known parameters set, every regrouped or unidentified standard parameter kept at
    /// its `prior` value, and each base value carried by its own standard parameter
    /// (`chi_i = chi_b,i - sum_k beta_ik prior_k`). Asymmetric friction does not fit the
    /// standard set and is refused.
    pub fn to_standard(&self, values: &[f64], prior: &[f64]) -> Result<Vec<f64>> {
        if self.friction == FrictionModel::Asymmetric {
            return Err(Error::setting(
                "estimation.friction",
                "asymmetric friction (Fv+, Fc+, Fv-, Fc-) cannot be written to a model file; use `symmetric`",
            ));
        }
        let n = self.n;
        let mut chi = prior.to_vec();
        for (c, v) in &self.known {
            chi[*c] = *v;
        }
        let mut rigid = vec![0.0; self.rigid.rank()];
        for (col, v) in self.columns.iter().zip(values) {
            match *col {
                Column::Rigid(i) => rigid[i] = *v,
                Column::Fv(j) => chi[j * N_STD + idx::FV] = *v,
                Column::Fc(j) => chi[j * N_STD + idx::FC] = *v,
                Column::Off(j) => chi[j * N_STD + idx::OFF] = *v,
                Column::MotorFv(k) => chi[N_STD * n + 3 * k + 1] = *v,
                Column::MotorFc(k) => chi[N_STD * n + 3 * k + 2] = *v,
                _ => unreachable!("asymmetric columns refused above"),
            }
        }
        let regrouped = self.rigid.base_values(&chi);
        for (i, &c) in self.rigid.independent.iter().enumerate() {
            chi[c] += rigid[i] - regrouped[i];
        }
        Ok(chi)
    }

    /// A model carrying identified values with every regrouped standard parameter at zero
    /// (the controller's model in IDIM-ILIC: nothing but the identified values).
    pub fn to_model(&self, model: &Model, values: &[f64]) -> Result<Model> {
        model.with_standard_parameters(&self.to_standard(values, &vec![0.0; model.n_std()])?)
    }

    /// A model carrying identified values, the regrouped standard parameters at `model`'s
    /// own (prior) values.
    pub fn to_model_with_prior(&self, model: &Model, values: &[f64]) -> Result<Model> {
        model.with_standard_parameters(&self.to_standard(values, &model.standard_parameters())?)
    }

    /// For each rigid base parameter: its name, the standard parameter that carries its value
    /// in [`to_standard`](Self::to_standard), and the regrouped ones (kept at their prior).
    pub fn carriers(&self, model: &Model) -> Vec<(String, String, Vec<String>)> {
        (0..self.rigid.rank())
            .map(|i| {
                let dep = (0..self.rigid.dependent.len()).filter(|&k| self.rigid.beta[(i, k)] != 0.0).map(|k| model.standard_name(self.rigid.dependent[k])).collect();
                (self.rigid.names[i].clone(), model.standard_name(self.rigid.independent[i]), dep)
            })
            .collect()
    }
}
