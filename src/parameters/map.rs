//! The identified vector as a linear image of the standard parameters: `chi = K chi_st`
//! ([GJJ] eq. 6; the regrouping `chi_b = chi_1 + beta chi_2` for the rigid part, the drive
//! terms one to one). Physically consistent identification works on `chi_st` and needs it.

use super::{Column, ParameterModel};
use crate::model::{params::idx, N_STD};

/// What carries a share of an identified column: a standard parameter, or the column itself
/// when it has no standard parameter of its own (the asymmetric friction terms).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Carrier {
    /// Index into the model's standard parameters.
    Standard(usize),
    /// Index into the identified columns.
    Column(usize),
}

impl ParameterModel {
    /// For each identified column, the carriers it adds up with their coefficients:
    /// `chi_c = sum_k coef_k x_k`. Known standard parameters never appear (their torque is
    /// subtracted from the data).
    pub fn standard_map(&self) -> Vec<Vec<(Carrier, f64)>> {
        let n = self.n;
        let std = |j: usize, k: usize| Carrier::Standard(j * N_STD + k);
        let motor = |k: usize, off: usize| Carrier::Standard(N_STD * n + 3 * k + off);
        self.columns
            .iter()
            .enumerate()
            .map(|(c, col)| match *col {
                Column::Rigid(i) => {
                    let mut terms = vec![(Carrier::Standard(self.rigid.independent[i]), 1.0)];
                    for (k, &d) in self.rigid.dependent.iter().enumerate() {
                        let b = self.rigid.beta[(i, k)];
                        if b != 0.0 && !self.known.iter().any(|(kc, _)| *kc == d) {
                            terms.push((Carrier::Standard(d), b));
                        }
                    }
                    terms
                }
                Column::Fv(j) => vec![(std(j, idx::FV), 1.0)],
                Column::Fc(j) => vec![(std(j, idx::FC), 1.0)],
                Column::Off(j) => vec![(std(j, idx::OFF), 1.0)],
                Column::MotorFv(k) => vec![(motor(k, 1), 1.0)],
                Column::MotorFc(k) => vec![(motor(k, 2), 1.0)],
                Column::FvPos(_) | Column::FcPos(_) | Column::FvNeg(_) | Column::FcNeg(_) => vec![(Carrier::Column(c), 1.0)],
            })
            .collect()
    }

    /// Each identified parameter's terms `(coefficient, name)` in the standard parameters of
    /// `model` (the parameter's own name for a column without one): what its expression
    /// says, at full precision.
    pub fn terms(&self, model: &crate::model::Model) -> Vec<Vec<(f64, String)>> {
        self.standard_map()
            .into_iter()
            .enumerate()
            .map(|(c, terms)| {
                terms
                    .into_iter()
                    .map(|(carrier, coef)| match carrier {
                        Carrier::Standard(k) => (coef, model.standard_name(k)),
                        Carrier::Column(_) => (coef, self.names[c].clone()),
                    })
                    .collect()
            })
            .collect()
    }

    /// Whether an identified column is a friction magnitude that a physical drive keeps
    /// non-negative (every friction term; the asymmetric ones are magnitudes too: the
    /// negative side's columns carry the sign).
    pub fn is_friction(&self, c: usize) -> bool {
        !matches!(self.columns[c], Column::Rigid(_) | Column::Off(_))
    }
}
