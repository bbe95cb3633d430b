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
//! The whole consistent vector goes into the controller: mixing consistent values with kept
//! ones can leave the physical set, and solving with the kept ones pinned fits the essential
//! ones conditionally on stale values (tried: on the TX40 the smallest products of inertia
//! then settled 3 to 25 times their truth). The essential selection still says which
//! parameters the window determines (`updated`).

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

    /// The consistent parameters of a window, from its factor and the previous window's
    /// standard set.
    pub fn solve(&mut self, model: &Model, pm: &ParameterModel, sol: &WindowSolution) -> Result<Vec<f64>> {
        let c = solve(model, pm, &sol.factor, &sol.values, &self.prior, &self.settings, None)?;
        self.prior.standard = c.standard;
        self.prior.columns = c.values.clone();
        Ok(c.values)
    }
}
