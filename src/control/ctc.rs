//! Computed Torque Control (paper eq. 11-16):
//! `tau = IDM(q_r, qd_r, w) chi_hat`, `w = Kp e + Kv e_dot + qdd_r`, `e = q_r - q`,
//! `Kp = omega^2`, `Kv = 2 xi omega`, Coulomb column `(2/pi) atan(alpha qd_r)`.

use super::Controller;
use crate::dynamics::Coulomb;
use crate::error::{Error, Result};
use crate::parameters::{ParameterModel, RowsWorkspace};
use crate::model::Model;

/// How the velocity error `e_dot` is formed from sampled positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EdotMode {
    /// Paper eq. 25: `e_dot = qd_r - (q_k - q_(k-1)) / T` (lags the true velocity by T/2).
    Backward,
    /// `e_dot = (e_k - e_(k-1)) / T`: the same lag on both terms, so no steady offset while
    /// accelerating.
    ErrorDifference,
}

pub struct Ctc {
    model: Model,
    pm: ParameterModel,
    /// Current estimates `chi_hat` in the order of `pm.names`.
    chi: Vec<f64>,
    pub kp: Vec<f64>,
    pub kv: Vec<f64>,
    pub alpha: f64,
    pub edot: EdotMode,
    dt: f64,
    ws: RowsWorkspace,
    rows: Vec<f64>,
    w: Vec<f64>,
    prev_q: Vec<f64>,
    prev_e: Vec<f64>,
    started: bool,
}

impl Ctc {
    /// CTC of `model`'s structure with parameters `chi` (base + friction, in `pm` order).
    #[allow(clippy::too_many_arguments)]
    pub fn new(model: &Model, pm: ParameterModel, chi: Vec<f64>, omega: f64, xi: f64, alpha: f64, edot: EdotMode, dt: f64) -> Result<Ctc> {
        let n = model.dof();
        if chi.len() != pm.len() {
            return Err(Error::setting("controller.initial", format!("{} values for {} parameters", chi.len(), pm.len())));
        }
        if !(omega > 0.0 && xi > 0.0 && alpha > 0.0 && dt > 0.0) {
            return Err(Error::setting("controller", "omega, xi, alpha and the period must be positive"));
        }
        Ok(Ctc {
            model: model.clone(),
            ws: pm.workspace(model),
            rows: vec![0.0; n * pm.len()],
            pm,
            chi,
            kp: vec![omega * omega; n],
            kv: vec![2.0 * xi * omega; n],
            alpha,
            edot,
            dt,
            w: vec![0.0; n],
            prev_q: vec![0.0; n],
            prev_e: vec![0.0; n],
            started: false,
        })
    }

    /// Replace `chi_hat` while running (an IDIM-ILIC update).
    pub fn set_parameters(&mut self, chi: &[f64]) {
        self.chi.copy_from_slice(chi);
    }
    /// Exchange `chi_hat` with `chi` (same length), allocating nothing: the update built
    /// off the control thread takes the old values back with it.
    pub fn swap_parameters(&mut self, chi: &mut Vec<f64>) {
        assert_eq!(chi.len(), self.chi.len(), "Ctc::swap_parameters: {} values for {} parameters", chi.len(), self.chi.len());
        std::mem::swap(&mut self.chi, chi);
    }
    pub fn parameters(&self) -> &[f64] {
        &self.chi
    }
    pub fn parameter_model(&self) -> &ParameterModel {
        &self.pm
    }

    /// The feedback acceleration `Kp e + Kv e_dot` at this sample (advances the `e_dot`
    /// state, as [`command`](Controller::command) does): for a caller that forms the
    /// feed-forward itself (the IDIM-ILIC improved formulation).
    pub fn feedback(&mut self, q: &[f64], qr: &[f64], qdr: &[f64], out: &mut [f64]) {
        let n = q.len();
        if !self.started {
            self.prev_q.copy_from_slice(q);
            for j in 0..n {
                self.prev_e[j] = qr[j] - q[j];
            }
            self.started = true;
        }
        for j in 0..n {
            let e = qr[j] - q[j];
            let e_dot = match self.edot {
                EdotMode::Backward => qdr[j] - (q[j] - self.prev_q[j]) / self.dt,
                EdotMode::ErrorDifference => (e - self.prev_e[j]) / self.dt,
            };
            out[j] = self.kp[j] * e + self.kv[j] * e_dot;
            self.prev_q[j] = q[j];
            self.prev_e[j] = e;
        }
    }
}

impl Controller for Ctc {
    fn command(&mut self, q: &[f64], qr: &[f64], qdr: &[f64], qddr: &[f64], tau: &mut [f64]) {
        let n = q.len();
        let mut w = std::mem::take(&mut self.w);
        self.feedback(q, qr, qdr, &mut w);
        for j in 0..n {
            w[j] += qddr[j];
        }
        self.w = w;
        self.pm.rows_into(&self.model, &mut self.ws, qr, qdr, &self.w, Coulomb::Smooth { alpha: self.alpha }, &mut self.rows);
        let p = self.pm.len();
        for i in 0..n {
            tau[i] = (0..p).map(|c| self.rows[i * p + c] * self.chi[c]).sum();
        }
    }
}
