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

/// A structural entry (index into [`ParameterModel::structure`], offset in the row-major rows)
/// taken from the standard regressor at `standard`.
#[derive(Debug, Clone, Copy)]
struct Copied {
    entry: usize,
    offset: usize,
    standard: usize,
}

/// A structural entry computed from the velocities: its column (and a coupled motor's
/// coefficient in the entry's row).
#[derive(Debug, Clone, Copy)]
struct Computed {
    entry: usize,
    offset: usize,
    col: Column,
    coef: f64,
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
    /// Standard parameters outside the torque model (drive terms switched off): zero in
    /// what it writes, since the identified torques hold none of them.
    outside: Vec<usize>,
    /// The joints each coupled motor turns with, and their coefficients.
    motors: Vec<Vec<(usize, f64)>>,
    /// How [`rows_from_standard`](Self::rows_from_standard) and
    /// [`entries_from_standard`](Self::entries_from_standard) fill the structural entries:
    /// those copied from the standard regressor, and those computed from `qd`.
    copies: Vec<Copied>,
    computed: Vec<Computed>,
    /// The entries of the columns that are functions of the joint velocities alone
    /// (friction and offsets, a coupled motor's with its coefficient in `coef`), for
    /// [`velocity_entries_into`](Self::velocity_entries_into).
    velocity: Vec<Computed>,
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
        let (mut columns, mut names) = (Vec::new(), Vec::new());
        for j in 0..n {
            for (i, &c) in rigid.independent.iter().enumerate() {
                let owner = if c < N_STD * n { c / N_STD } else { motor_row((c - N_STD * n) / 3) };
                if owner == j {
                    columns.push(Column::Rigid(i));
                    names.push(rigid.names[i].clone());
                }
            }
            for (col, name) in drive_columns(model, spec, j, drive[j], &is_known) {
                columns.push(col);
                names.push(name);
            }
        }
        let offset = drive.iter().any(|d| d.off);
        let outside = outside_of(model, &candidates, &known, &columns);
        let mut pm = ParameterModel { n, rigid, friction: spec.friction, offset, columns, names, structure: Vec::new(), known, outside, motors, copies: Vec::new(), computed: Vec::new(), velocity: Vec::new() };
        pm.structure = pm.structure_of(model);
        (pm.copies, pm.computed, pm.velocity) = pm.rows_plan(model);
        Ok(pm)
    }

    /// The standard parameters that are outside the torque model.
    pub fn outside(&self) -> &[usize] {
        &self.outside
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

    /// The copies and computed entries of [`rows_from_standard`](Self::rows_from_standard),
    /// and the velocity-only entries; every structural entry is either copied or computed.
    fn rows_plan(&self, model: &Model) -> (Vec<Copied>, Vec<Computed>, Vec<Computed>) {
        let (n, p, ns) = (self.n, self.columns.len(), model.n_std());
        let standard_column = |col: &Column| match *col {
            Column::Rigid(i) => Some(self.rigid.independent[i]),
            Column::MotorFv(k) => Some(N_STD * n + 3 * k + 1),
            Column::MotorFc(k) => Some(N_STD * n + 3 * k + 2),
            _ => None,
        };
        let (mut copies, mut computed, mut velocity) = (Vec::new(), Vec::new(), Vec::new());
        for (entry, e) in self.structure.iter().enumerate() {
            let (col, offset) = (self.columns[e.col], e.offset(p));
            let coef = match col {
                Column::MotorFv(k) | Column::MotorFc(k) => self.motors[k].iter().find(|(j, _)| *j == e.row).map_or(0.0, |(_, c)| *c),
                _ => 1.0,
            };
            match standard_column(&col) {
                Some(sc) => copies.push(Copied { entry, offset, standard: e.row * ns + sc }),
                None => computed.push(Computed { entry, offset, col, coef }),
            }
            if !matches!(col, Column::Rigid(_)) {
                velocity.push(Computed { entry, offset, col, coef });
            }
        }
        (copies, computed, velocity)
    }

    /// [`rows_into`](Self::rows_into) from the state's standard regressor `standard`
    /// (`n x Ns`, computed with the same `coulomb`), as a batch of states provides it; the
    /// known parameters' torque goes to `known` (`n`).
    pub fn rows_from_standard(&self, model: &Model, standard: &[f64], qd: &[f64], known: &mut [f64], out: &mut [f64]) {
        let (n, p) = (self.n, self.columns.len());
        assert!(out.len() == n * p, "rows_from_standard: slice lengths do not fit the model");
        out.fill(0.0);
        // The entries outside the structure are zero in the standard regressor too.
        self.fill_from_standard(model, standard, qd, known, out, |c| c.offset, |c| c.offset);
    }

    /// The structural entries of the rows at one state, in the order of
    /// [`structure`](Self::structure) (`out.len() == structure.len()`): the rows without
    /// their zeros, as the identifier filters them. Allocates nothing.
    #[allow(clippy::too_many_arguments)]
    pub fn entries_into(&self, model: &Model, ws: &mut RowsWorkspace, q: &[f64], qd: &[f64], qdd: &[f64], coulomb: Coulomb, out: &mut [f64]) {
        regressor_into(model, &mut ws.data, q, qd, qdd, coulomb, &mut ws.standard);
        self.entries_from_standard(model, &ws.standard, qd, &mut ws.known, out);
    }

    /// [`entries_into`](Self::entries_into) from the state's standard regressor, as
    /// [`rows_from_standard`](Self::rows_from_standard) is for the rows.
    pub fn entries_from_standard(&self, model: &Model, standard: &[f64], qd: &[f64], known: &mut [f64], out: &mut [f64]) {
        assert!(out.len() == self.structure.len(), "entries_from_standard: {} entries for a structure of {}", out.len(), self.structure.len());
        self.fill_from_standard(model, standard, qd, known, out, |c| c.entry, |c| c.entry);
    }

    /// The copies and computed entries into `out` at the index `at` gives (the rows' offset
    /// or the entry's index), and the known parameters' torque into `known`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn fill_from_standard(&self, model: &Model, standard: &[f64], qd: &[f64], known: &mut [f64], out: &mut [f64], at: impl Fn(&Copied) -> usize, at_computed: impl Fn(&Computed) -> usize) {
        let n = self.n;
        let std_rows = RowsView::new(standard, model.n_std());
        assert!(standard.len() == n * model.n_std() && qd.len() == n, "rows from the standard regressor: slice lengths do not fit the model");
        for c in &self.copies {
            out[at(c)] = standard[c.standard];
        }
        for c in &self.computed {
            if let Some(j) = c.col.joint() {
                // Fc: the standard regressor's own entry, the same value with one atan fewer.
                out[at_computed(c)] = c.col.of_velocity(qd, || std_rows.get(Entry { row: j, col: N_STD * j + idx::FC }));
            }
        }
        if !self.known.is_empty() {
            for (r, k) in known.iter_mut().enumerate().take(n) {
                *k = self.known.iter().map(|(c, v)| std_rows.get(Entry { row: r, col: *c }) * v).sum();
            }
        }
    }

    /// The structural entries (in the order of [`structure`](Self::structure)) at velocity
    /// `qd` whose columns are functions of the joint velocities alone (viscous and Coulomb
    /// friction, offsets, a coupled motor's friction), the same values as
    /// [`entries_into`](Self::entries_into) writes there; every other entry of `out` is left
    /// as it is. Costs no kinematics: a quadrature over a hold evaluates these at points where
    /// it interpolates the rest. Allocates nothing.
    pub fn velocity_entries_into(&self, model: &Model, ws: &mut RowsWorkspace, qd: &[f64], coulomb: Coulomb, out: &mut [f64]) {
        assert!(qd.len() == self.n && out.len() == self.structure.len(), "velocity_entries_into: slice lengths do not fit the model");
        let coul = &mut ws.data.coulomb;
        coulomb.eval_into(qd, coul);
        for c in &self.velocity {
            out[c.entry] = match c.col {
                Column::MotorFv(k) => c.coef * model.coupled_motors()[k].velocity(qd),
                Column::MotorFc(k) => c.coef * coulomb.eval(model.coupled_motors()[k].velocity(qd)),
                col => col.of_velocity(qd, || col.joint().map_or(0.0, |j| coul[j])),
            };
        }
    }

    /// Each row's entries in [`structure`](Self::structure), which lists them row by row.
    pub fn row_entries(&self) -> Vec<std::ops::Range<usize>> {
        (0..self.n).map(|i| self.structure.partition_point(|e| e.row < i)..self.structure.partition_point(|e| e.row <= i)).collect()
    }

    /// The entries (indices into [`structure`](Self::structure)) that
    /// [`velocity_entries_into`](Self::velocity_entries_into) writes.
    pub fn velocity_entries(&self) -> impl Iterator<Item = usize> + '_ {
        self.velocity.iter().map(|c| c.entry)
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
    /// and known parameters set, the drive terms outside the torque model at zero, every
    /// regrouped or unidentified standard parameter kept at its `prior` value, and each base value carried by its own standard parameter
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
        for &c in &self.outside {
            chi[c] = 0.0;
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

/// The standard parameters no column, candidate rigid parameter or known value covers: the
/// drive terms (rotor inertia, friction, offset; a coupled motor's) the parameter set leaves
/// out of the torque model.
fn outside_of(model: &Model, candidates: &[usize], known: &[(usize, f64)], columns: &[Column]) -> Vec<usize> {
    let n = model.dof();
    let mut covered = vec![false; model.n_std()];
    candidates.iter().chain(known.iter().map(|(c, _)| c)).for_each(|&c| covered[c] = true);
    for col in columns {
        let c = match *col {
            Column::Rigid(_) => continue,
            Column::Fv(j) | Column::FvPos(j) | Column::FvNeg(j) => N_STD * j + idx::FV,
            Column::Fc(j) | Column::FcPos(j) | Column::FcNeg(j) => N_STD * j + idx::FC,
            Column::Off(j) => N_STD * j + idx::OFF,
            Column::MotorFv(k) => N_STD * n + 3 * k + 1,
            Column::MotorFc(k) => N_STD * n + 3 * k + 2,
        };
        covered[c] = true;
    }
    (0..model.n_std()).filter(|&c| !covered[c] && (c >= N_STD * n || c % N_STD >= N_INERTIAL)).collect()
}

/// Joint `j`'s drive columns and their names, in the published order: friction (`Fv`, `Fc`;
/// asymmetric `Fv+`, `Fc+`, `Fv-`, `Fc-`), the offset, then the friction of the coupled
/// motors it drives; those given as known left out.
fn drive_columns(model: &Model, spec: &ParameterSpec, j: usize, drive: DriveTerms, is_known: &dyn Fn(usize) -> bool) -> Vec<(Column, String)> {
    let (n, j1) = (model.dof(), j + 1);
    let std = |k: usize| N_STD * j + k;
    let mut out = Vec::new();
    match spec.friction {
        FrictionModel::Symmetric => {
            if drive.fv && !is_known(std(idx::FV)) {
                out.push((Column::Fv(j), format!("Fv{j1}")));
            }
            if drive.fc && !is_known(std(idx::FC)) {
                out.push((Column::Fc(j), format!("Fc{j1}")));
            }
        }
        FrictionModel::Asymmetric => {
            for (sign, fv, fc) in [("+", Column::FvPos(j), Column::FcPos(j)), ("-", Column::FvNeg(j), Column::FcNeg(j))] {
                if drive.fv {
                    out.push((fv, format!("Fv{j1}{sign}")));
                }
                if drive.fc {
                    out.push((fc, format!("Fc{j1}{sign}")));
                }
            }
        }
        FrictionModel::None => {}
    }
    if drive.off && !is_known(std(idx::OFF)) {
        out.push((Column::Off(j), format!("OFF{j1}")));
    }
    for (k, m) in model.coupled_motors().iter().enumerate().filter(|(_, m)| m.motor == j) {
        let c = N_STD * n + 3 * k;
        if drive.fv && spec.friction != FrictionModel::None && !is_known(c + 1) {
            out.push((Column::MotorFv(k), format!("Fvm{}", m.motor + 1)));
        }
        if drive.fc && spec.friction != FrictionModel::None && !is_known(c + 2) {
            out.push((Column::MotorFc(k), format!("Fcm{}", m.motor + 1)));
        }
    }
    out
}
