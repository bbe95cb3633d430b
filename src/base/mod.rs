//! Base parameters (paper eq. 6): the `b` independent columns of the standard regressor and
//! the regrouping relations `chi_b = chi_1 + beta chi_2`, found numerically by QR on the
//! regressor stacked over random states.

pub use crate::linalg::Pivoting;

use crate::dynamics::{regressor_into, Coulomb, Data};
use crate::error::{Error, Result};
use crate::linalg::{lstsq, priority_split, rank_revealing_qr};
use crate::model::{params, JointType, Model, N_INERTIAL, N_STD};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};

/// Which standard parameters may enter the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ParameterSet {
    /// All 14 per joint.
    Full,
    /// The 10 inertial parameters per link (`XX .. M`) only.
    Inertial,
    /// Inertial parameters and rotor inertia (`XX .. Ia`): everything but friction and offset,
    /// which identification models separately (symmetric or asymmetric friction).
    Rigid,
}

impl ParameterSet {
    /// Whether standard column `c` of `model` is in the set (a coupled motor's `Iam` is a
    /// rotor inertia, its `Fvm`, `Fcm` are friction).
    pub fn includes(self, model: &Model, c: usize) -> bool {
        let joint_cols = N_STD * model.dof();
        let k = if c < joint_cols { c % N_STD } else { [params::idx::IA, params::idx::FV, params::idx::FC][(c - joint_cols) % 3] };
        match self {
            ParameterSet::Full => true,
            ParameterSet::Inertial => k < N_INERTIAL,
            ParameterSet::Rigid => k <= params::idx::IA,
        }
    }
}

/// Settings of the numerical base-parameter computation.
#[derive(Debug, Clone, Copy)]
pub struct BaseOptions {
    /// Random states stacked into the observation matrix (default 60).
    pub states: usize,
    /// Seed of the random states (default 1): the result is reproducible.
    pub seed: u64,
    /// Rank tolerance: a unit-norm column is dependent when the part of it orthogonal to the
    /// columns kept before it has norm below `tol` (default 1e-8, far above the round-off of
    /// exact dependencies; NOTES.md, "Rank decisions").
    pub tol: f64,
    pub pivoting: Pivoting,
    pub set: ParameterSet,
}

impl Default for BaseOptions {
    fn default() -> Self {
        BaseOptions {
            states: 60,
            seed: 1,
            tol: 1e-8,
            pivoting: Pivoting::Priority,
            set: ParameterSet::Full,
        }
    }
}

/// The base parameters of a model and how they regroup the standard ones.
#[derive(Debug, Clone)]
pub struct BaseParameters {
    n_std: usize,
    /// Standard columns kept as base columns (`W_b = W_st[:, independent]`), increasing.
    pub independent: Vec<usize>,
    /// Standard columns regrouped into the base ones (or not identifiable at all).
    pub dependent: Vec<usize>,
    /// `beta` (`b x (Ns - b)`): `chi_b = chi_st[independent] + beta chi_st[dependent]`.
    pub beta: DMatrix<f64>,
    /// Base parameter names (`ZZ1R`, `Fv1`, ...).
    pub names: Vec<String>,
    /// Regrouping expressions (`ZZ1R = ZZ1 + Ia1 + YY2`).
    pub expressions: Vec<String>,
    /// Standard columns that never affect the torque (excluded from any base parameter).
    pub unidentifiable: Vec<usize>,
}

impl BaseParameters {
    /// Each base parameter's terms `(coefficient, standard column)`: its own column with 1,
    /// then the columns regrouped into it with their `beta` coefficients.
    pub fn terms(&self) -> Vec<Vec<(f64, usize)>> {
        self.independent
            .iter()
            .enumerate()
            .map(|(i, &c)| std::iter::once((1.0, c)).chain(self.dependent.iter().enumerate().filter(|(k, _)| self.beta[(i, *k)] != 0.0).map(|(k, &d)| (self.beta[(i, k)], d))).collect())
            .collect()
    }

    /// Compute the base parameters of `model` from random states.
    pub fn compute(model: &Model, opts: &BaseOptions) -> Result<BaseParameters> {
        let candidates: Vec<usize> = (0..model.n_std()).filter(|&c| opts.set.includes(model, c)).collect();
        Self::compute_on(model, opts, &candidates)
    }

    /// The base parameters of the standard columns `candidates` (increasing); the other
    /// standard parameters are left out (unidentifiable here: not estimated, or known).
    pub fn compute_on(model: &Model, opts: &BaseOptions, candidates: &[usize]) -> Result<BaseParameters> {
        check_size(model, opts, candidates.len())?;
        let w = random_observation(model, opts, candidates);
        let ns = model.n_std();
        let names: Vec<String> = candidates.iter().map(|&c| model.standard_name(c)).collect();
        let mut base = Self::from_observation(&w, &names, opts.tol, opts.pivoting)?;
        // Map candidate indices back to standard columns; excluded columns are unidentifiable.
        let map = |v: &mut Vec<usize>| v.iter_mut().for_each(|c| *c = candidates[*c]);
        map(&mut base.independent);
        map(&mut base.dependent);
        map(&mut base.unidentifiable);
        let excluded: Vec<usize> = (0..ns).filter(|c| !candidates.contains(c)).collect();
        if !excluded.is_empty() {
            let b = base.independent.len();
            let mut beta = DMatrix::zeros(b, base.dependent.len() + excluded.len());
            beta.columns_mut(0, base.dependent.len()).copy_from(&base.beta);
            base.beta = beta;
            base.dependent.extend(&excluded);
            base.unidentifiable.extend(&excluded);
        }
        base.n_std = ns;
        Ok(base)
    }

    /// Base parameters of an observation matrix whose columns are named `names`.
    /// Fails if no column is excited at all.
    pub fn from_observation(
        w: &DMatrix<f64>,
        names: &[String],
        tol: f64,
        pivoting: Pivoting,
    ) -> Result<BaseParameters> {
        let norms: Vec<f64> = (0..w.ncols()).map(|c| w.column(c).norm()).collect();
        let (independent, dependent, mut beta) = match pivoting {
            // Blocks of columns: matrix products that pay their packing, short in-block passes.
            Pivoting::Priority => {
                // Large models: blocks of 128 pay the packing of the kept basis four times less
                // (150 joints: 5.1 s against 7.6 s, the same decisions).
                let s = priority_split(w, tol, 1e-10, if w.ncols() > 512 { 128 } else { 32 });
                (s.independent, s.dependent, s.beta)
            }
            Pivoting::LargestNorm => {
                let split = rank_revealing_qr(w, tol, 1e-10, pivoting);
                let mut independent = split.independent.clone();
                independent.sort_unstable();
                let mut dependent = split.dependent.clone();
                dependent.sort_unstable();
                let beta = lstsq(&w.select_columns(&independent), &w.select_columns(&dependent)).map_err(|e| Error::numerical(format!("base columns: {e}")))?;
                (independent, dependent, beta)
            }
        };
        if independent.is_empty() {
            return Err(Error::numerical("the observation matrix is zero: no parameter is excited"));
        }
        let n1: Vec<f64> = independent.iter().map(|&c| norms[c]).collect();
        let n2: Vec<f64> = dependent.iter().map(|&c| norms[c]).collect();
        let unidentifiable = clean_round_off(&mut beta, &n1, &n2, &dependent);
        let (out_names, expressions) = regrouping(&beta, &independent, &dependent, names);
        Ok(BaseParameters {
            n_std: w.ncols(),
            independent,
            dependent,
            beta,
            names: out_names,
            expressions,
            unidentifiable,
        })
    }

    /// Number of base parameters `b`.
    pub fn rank(&self) -> usize {
        self.independent.len()
    }
    /// Number of standard parameters this was computed for.
    pub fn n_std(&self) -> usize {
        self.n_std
    }

    /// The base values `chi_b = chi_1 + beta chi_2` of standard values `chi_st`.
    pub fn base_values(&self, chi_st: &[f64]) -> Vec<f64> {
        assert_eq!(chi_st.len(), self.n_std);
        (0..self.rank())
            .map(|i| {
                chi_st[self.independent[i]]
                    + self
                        .dependent
                        .iter()
                        .enumerate()
                        .map(|(k, &d)| self.beta[(i, k)] * chi_st[d])
                        .sum::<f64>()
            })
            .collect()
    }

    /// Standard values that reproduce base values `chi_b`: the base values on the base
    /// columns, zero elsewhere (`W_st chi_st = W_b chi_b`).
    pub fn standard_from_base(&self, chi_b: &[f64]) -> Vec<f64> {
        let mut chi = vec![0.0; self.n_std];
        for (i, &c) in self.independent.iter().enumerate() {
            chi[c] = chi_b[i];
        }
        chi
    }

    /// Base regressor rows from standard ones: `out[r * b + i] = std[r * Ns + independent[i]]`
    /// for `rows` row-major rows. Allocates nothing.
    pub fn select_columns(&self, std_rows: &[f64], rows: usize, out: &mut [f64]) {
        let (b, ns) = (self.rank(), self.n_std);
        for r in 0..rows {
            for (i, &c) in self.independent.iter().enumerate() {
                out[r * b + i] = std_rows[r * ns + c];
            }
        }
    }

    /// Index of a base parameter by name.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }
}

/// The random states stacked: `opts.states`, or for large models as few as the rank needs.
fn state_count(model: &Model, opts: &BaseOptions, candidates: usize) -> usize {
    let (n, ns) = (model.dof(), model.n_std());
    // Large models: a few rows per column, not 60 states per joint.
    if opts.states * n * candidates > 1_000_000 { (3 * ns).div_ceil(n) } else { opts.states }.max(ns / n + 10)
}

/// Refuse, with the estimate, a model whose base parameters would not finish in seconds or
/// fit in memory: the rank decision costs about `8 rows kept cols` operations and three
/// `rows x cols` matrices.
fn check_size(model: &Model, opts: &BaseOptions, candidates: usize) -> Result<()> {
    let rows = (state_count(model, opts, candidates) * model.dof()) as f64;
    let cols = candidates as f64;
    let ops = 8.0 * rows * (cols / 4.0) * cols;
    let bytes = 3.0 * 8.0 * rows * cols;
    // About 1e10 operations a second on one core (150 joints: 5.6e10 in 5.1 s, 200: 1.3e11
    // in 12 s): the bound keeps a model's base parameters within about 10 s.
    if ops > 1e11 || bytes > 1.5e9 {
        return Err(Error::model(format!(
            "{} joints ({} standard parameters): the base parameters would take about {ops:.1e} operations (about {:.0} s) and {:.1} GB; idim computes them for models of up to about 180 joints (1e11 operations, about 10 s)",
            model.dof(),
            candidates,
            ops / 1e10,
            bytes / 1e9
        )));
    }
    Ok(())
}

/// The standard regressor's `candidates` columns stacked over random states (seeded): joint
/// positions inside finite limits, velocities in (-2, 2), accelerations in (-5, 5).
fn random_observation(model: &Model, opts: &BaseOptions, candidates: &[usize]) -> DMatrix<f64> {
    let n = model.dof();
    let ns = model.n_std();
    let states = state_count(model, opts, candidates.len());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed);
    let mut data = Data::new(model);
    let mut w = DMatrix::zeros(states * n, candidates.len());
    let mut buf = vec![0.0; n * ns];
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for s in 0..states {
        for (j, joint) in model.joints().iter().enumerate() {
            let lim = joint.limits;
            q[j] = if (lim.q_max - lim.q_min).is_finite() {
                rng.random_range(lim.q_min..lim.q_max)
            } else {
                match joint.kind {
                    JointType::Revolute => rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
                    JointType::Prismatic => rng.random_range(-1.0..1.0),
                }
            };
            qd[j] = rng.random_range(-2.0..2.0);
            qdd[j] = rng.random_range(-5.0..5.0);
        }
        regressor_into(model, &mut data, &q, &qd, &qdd, Coulomb::Sign, &mut buf);
        for i in 0..n {
            for (c, &col) in candidates.iter().enumerate() {
                w[(s * n + i, c)] = buf[i * ns + col];
            }
        }
    }
    w
}

/// Clean round-off from `beta`: drop negligible couplings, snap near-integers (1, -1, 2 ...).
/// Dependent columns that are zero on the states (norms `n2`) are unidentifiable; returned.
fn clean_round_off(beta: &mut DMatrix<f64>, n1: &[f64], n2: &[f64], dependent: &[usize]) -> Vec<usize> {
    let max_norm = n1.iter().chain(n2).cloned().fold(0.0, f64::max);
    let mut unidentifiable = Vec::new();
    for k in 0..beta.ncols() {
        if n2[k] <= 1e-10 * max_norm {
            unidentifiable.push(dependent[k]);
            beta.column_mut(k).fill(0.0);
            continue;
        }
        for i in 0..beta.nrows() {
            let b = beta[(i, k)];
            if (b * n1[i]).abs() < 1e-12 * n2[k] {
                beta[(i, k)] = 0.0;
            } else if (b - b.round()).abs() < 1e-10 * b.abs().max(1.0) {
                beta[(i, k)] = b.round();
            }
        }
    }
    unidentifiable
}

/// Base parameter names (`R` when something is regrouped into them) and their regrouping
/// expressions (`ZZ1R = ZZ1 + Ia1 + YY2`).
fn regrouping(beta: &DMatrix<f64>, independent: &[usize], dependent: &[usize], names: &[String]) -> (Vec<String>, Vec<String>) {
    let mut out_names = Vec::with_capacity(independent.len());
    let mut expressions = Vec::with_capacity(independent.len());
    for (i, &c) in independent.iter().enumerate() {
        let regrouped: Vec<(f64, &str)> = (0..dependent.len()).filter(|&k| beta[(i, k)] != 0.0).map(|k| (beta[(i, k)], names[dependent[k]].as_str())).collect();
        let name = if regrouped.is_empty() { names[c].clone() } else { format!("{}R", names[c]) };
        let mut expr = format!("{} = {}", name, names[c]);
        for (b, dn) in regrouped {
            expr.push_str(&format_term(b, dn));
        }
        out_names.push(name);
        expressions.push(expr);
    }
    (out_names, expressions)
}

/// ` + 0.225 M3`, ` - YY3`, ...: the coefficient to 15 significant digits, trailing zeros
/// trimmed (a tool evaluating the expression gets the value to 1e-15; the QR leaves the
/// coefficients 1e-16 off their exact value, `0.17639999999999997` for 0.42^2).
fn format_term(b: f64, name: &str) -> String {
    let sign = if b < 0.0 { '-' } else { '+' };
    let a = b.abs();
    if a == 1.0 {
        format!(" {sign} {name}")
    } else {
        format!(" {sign} {} {name}", format_sig(a, 15))
    }
}

/// A number with `sig` significant digits, without trailing zeros.
pub fn format_sig(x: f64, sig: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-4..=6).contains(&mag) {
        return format!("{:.*e}", sig.saturating_sub(1), x);
    }
    let decimals = (sig as i32 - 1 - mag).max(0) as usize;
    let s = format!("{:.*}", decimals, x);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}
