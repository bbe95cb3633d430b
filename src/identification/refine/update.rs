//! One update of IDIM-IV or DIDIM from the weighted measured regressor `G W`, the weighted
//! simulated one `G W_s` and the weighted torque `G Y`, with its standard deviations.

use super::{LoopInputs, Method};
use crate::consistency::{Consistency, Prior};
use crate::error::{Error, Result};
use crate::identification::{solve_blocks_factored, Observation};
use crate::model::Model;
use crate::parameters::ParameterModel;
use nalgebra::{DMatrix, DVector};

/// The estimate of one update.
#[derive(Debug, Clone)]
pub struct Update {
    pub values: Vec<f64>,
    /// Standard deviations: DIDIM's from its least squares (eq. 9 on `W_s`); IDIM-IV's
    /// `sigma^2 (Z'W)^-1 Z'Z (W'Z)^-1`, `sigma^2 = ||G (Y - W chi)||^2 / (r - b)`.
    pub std: Vec<f64>,
    /// The residual's standard deviation (weighted rows).
    pub sigma: f64,
    /// The triangular factor of `[G W_s | G Y]` (DIDIM) or `[G W_s | G W_s chi_iv]` (IDIM-IV):
    /// the metric a consistent projection uses.
    pub factor: DMatrix<f64>,
    /// The projection's result with `consistency = "lmi"`.
    pub consistent: Option<crate::consistency::ConsistentSolution>,
}

impl Update {
    /// Replace the values by the physically consistent set closest in the update's metric.
    pub fn project(&mut self, model: &Model, pm: &ParameterModel, prior: &Prior, settings: &Consistency) -> Result<()> {
        let c = crate::consistency::solve(model, pm, &self.factor, &self.values, prior, settings)?;
        self.values = c.values.clone();
        self.consistent = Some(c);
        Ok(())
    }
}

/// `||G (Y - W chi)||` for IDIM-IV (`W` measured), `||G (Y - W_s chi)||` for DIDIM (`z`; the
/// measured `W` before the first simulation).
pub fn residual_norm(method: Method, gw: &DMatrix<f64>, z: Option<&DMatrix<f64>>, gy: &DVector<f64>, values: &[f64]) -> f64 {
    let m = match (method, z) {
        (Method::Didim, Some(z)) => z,
        _ => gw,
    };
    (gy - m * DVector::from_column_slice(values)).norm()
}

/// The update on the excited columns (the others stay at zero).
pub fn solve(method: Method, gw: &DMatrix<f64>, z: &DMatrix<f64>, gy: &DVector<f64>, obs: &Observation, inputs: &LoopInputs) -> Result<Update> {
    let est = inputs.estimation;
    match method {
        Method::Didim => {
            let (s, factor) = solve_blocks_factored(z, gy, &obs.row_blocks(), &obs.used, est.sigma, est.rank_tol)?;
            Ok(Update { values: s.values, std: s.std, sigma: s.sigma_rho, factor, consistent: None })
        }
        Method::Iv => iv(gw, z, gy, obs, inputs.excited),
        Method::Ls => Err(Error::setting("estimation.method", "\"ls\" does not iterate")),
    }
}

/// IDIM-IV: `(Z'W) chi = Z'Y` on the excited columns, by LU.
fn iv(gw: &DMatrix<f64>, z: &DMatrix<f64>, gy: &DVector<f64>, obs: &Observation, excited: &[bool]) -> Result<Update> {
    let cols: Vec<usize> = (0..gw.ncols()).filter(|c| excited[*c]).collect();
    let (ws, zs) = (gw.select_columns(&cols), z.select_columns(&cols));
    let a = zs.transpose() * &ws;
    let lu = a.clone().lu();
    let x = lu.solve(&(zs.transpose() * gy)).ok_or_else(|| Error::numerical("IDIM-IV: Z'W is singular (the simulated closed loop does not excite the parameters the measured one does)"))?;
    let e = gy - &ws * &x;
    let rows = obs.used_rows();
    let dof = rows.saturating_sub(cols.len()).max(1);
    let sigma = (e.norm_squared() / dof as f64).sqrt();
    let inv = lu.try_inverse().ok_or_else(|| Error::numerical("IDIM-IV: Z'W is singular"))?;
    let cov = &inv * (zs.transpose() * &zs) * inv.transpose() * (sigma * sigma);
    let (mut values, mut std) = (vec![0.0; gw.ncols()], vec![0.0; gw.ncols()]);
    for (i, &c) in cols.iter().enumerate() {
        values[c] = x[i];
        std[c] = cov[(i, i)].max(0.0).sqrt();
    }
    // The metric of the instruments about the IV estimate, with the residual's part outside
    // their span as the floor: the factor of [Z | r] is [[R, c], [0, rho]]; that of
    // [Z | Z chi_iv + r_perp] is [[R, R chi_iv], [0, rho]].
    let r_full = gy - gw * DVector::from_column_slice(&values);
    let mut factor = crate::linalg::stacked_factor(z, Some(&r_full), &obs.row_blocks());
    let p = gw.ncols();
    let top = factor.view((0, 0), (p, p)) * DVector::from_column_slice(&values);
    factor.view_mut((0, p), (p, 1)).copy_from(&top);
    Ok(Update { values, std, sigma, factor, consistent: None })
}
