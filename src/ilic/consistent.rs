//! The physically consistent window update (`[ilic] consistency = "lmi"`): the window's LS
//! solved again over the standard parameters under the constraints of
//! [`crate::consistency`], so that `chi_hat^k` is the base image of a physical robot at every
//! window: its mass matrix is positive definite at every configuration, not only at the
//! states a check visits.
//!
//! The prior of window `k` is window `k - 1`'s consistent standard set (a proximal step: the
//! directions the window does not see stay where they were), and before the first window
//! `chi_hat^0` carried by its own standard parameters, its bodies raised to a typical link's
//! (`chi_hat^0` need not be physical: zero bodies are common).
//!
//! The essential selection still decides: the window's consistent estimate gives the
//! essential values, the others are kept, and that mix is made physical (the nearest
//! physical robot in the window's column scale, the mix itself when it is one). Solving the
//! window with the kept values pinned instead fits the essential ones conditionally on stale
//! values (tried: on the TX40 the smallest products of inertia then settled 3 to 25 times
//! their truth); taking the whole consistent vector lets a short noisy window set the
//! parameters it cannot see (tried: the 2-joint arm with 1 s windows diverged at 1.8 s).

use super::WindowSolution;
use crate::consistency::{solve, Consistency, Prior, PriorWeight};
use crate::error::Result;
use crate::model::Model;
use crate::parameters::ParameterModel;

/// What the consistent update carries from window to window.
#[derive(Debug, Clone)]
pub struct ConsistentUpdate {
    prior: Prior,
    settings: Consistency,
}

impl ConsistentUpdate {
    pub fn new(model: &Model, pm: &ParameterModel, chi0: &[f64]) -> Result<ConsistentUpdate> {
        let standard = pm.to_standard(chi0, &vec![0.0; model.n_std()])?;
        // The best consistent fit: a window's smallest essential parameters (products of
        // inertia of 1e-6 of the torque) would be the prior's under any error budget.
        let settings = Consistency { prior_weight: PriorWeight::Minimal, ..Consistency::default() };
        Ok(ConsistentUpdate { prior: Prior { standard, columns: chi0.to_vec(), body_floor: 1.0 }, settings })
    }

    /// The consistent parameters of a window: the window's consistent estimate (from its
    /// factor and the previous window's standard set), its essential values beside the kept
    /// ones of `chi`, and that mix made consistent: the nearest physical robot to it in the
    /// window's own column scale (the mix itself when it is physical).
    pub fn solve(&mut self, model: &Model, pm: &ParameterModel, sol: &WindowSolution, chi: &[f64], essential: &[bool]) -> Result<Vec<f64>> {
        let joint = solve(model, pm, &sol.factor, &sol.values, &self.prior, &self.settings)?;
        let p = chi.len();
        let mix: Vec<f64> = (0..p).map(|i| if essential[i] { joint.values[i] } else { chi[i] }).collect();
        // `||D (K x - mix)||` as a factor: D the window's column norms (each parameter in
        // the units of its torque), the mix as the "torque".
        let r = &sol.factor;
        let mut target = nalgebra::DMatrix::zeros(p + 1, p + 1);
        for i in 0..p {
            let d = r.column(i).norm().max(1e-12 * r.norm());
            target[(i, i)] = d;
            target[(i, p)] = d * mix[i];
        }
        let near = Prior { standard: joint.standard.clone(), columns: joint.values.clone(), body_floor: self.prior.body_floor };
        let c = solve(model, pm, &target, &mix, &near, &self.settings)?;
        self.prior.standard = c.standard;
        self.prior.columns = c.values.clone();
        Ok(c.values)
    }
}
