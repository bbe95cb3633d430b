//! The regressor of the noise-free reference over one zero-order hold ([GJJ] eq. 23-24): the
//! rows that the identifier pairs with the torque held over `[t_k, t_k + T]`.
//!
//! The paper samples them at `t_k`; the improved formulation averages them over the hold
//! (Simpson on each piece between the trajectory's acceleration switches), which removes the
//! `Fv T / (2 M)` bias on M of sampling at `t_k`.

use super::Formulation;
use crate::dynamics::Coulomb;
use crate::model::Model;
use crate::parameters::{ParameterModel, RowsWorkspace};
use crate::trajectory::Trajectory;

/// The rows at the end of the previous hold, reused as the next hold's start when the
/// reference has no acceleration switch there (`t` is NaN otherwise).
#[derive(Debug, Clone)]
struct EndCache {
    rows: Vec<f64>,
    qd: Vec<f64>,
    t: f64,
}

/// Hold-averaged (or sampled) observation rows of the reference, one hold at a time.
/// Allocates nothing after construction.
pub struct HoldAverager {
    model: Model,
    pm: ParameterModel,
    trajectory: Box<dyn Trajectory>,
    formulation: Formulation,
    coulomb: Coulomb,
    dt: f64,
    ws: RowsWorkspace,
    ref_buf: [Vec<f64>; 3],
    /// Rows at one instant, and at the hold's start.
    rows: Vec<f64>,
    start: Vec<f64>,
    end: EndCache,
    /// The rows of the current hold (`n x p`, row-major).
    acc: Vec<f64>,
    /// Joints whose reference velocity is zero at the start of the current hold.
    at_rest: Vec<bool>,
}

impl HoldAverager {
    pub fn new(model: &Model, pm: &ParameterModel, trajectory: Box<dyn Trajectory>, formulation: Formulation, coulomb: Coulomb, dt: f64) -> HoldAverager {
        let (n, p) = (model.dof(), pm.len());
        HoldAverager {
            ws: pm.workspace(model),
            ref_buf: std::array::from_fn(|_| vec![0.0; n]),
            rows: vec![0.0; n * p],
            start: vec![0.0; n * p],
            end: EndCache { rows: vec![0.0; n * p], qd: vec![0.0; n], t: f64::NAN },
            acc: vec![0.0; n * p],
            at_rest: vec![false; n],
            model: model.clone(),
            pm: pm.clone(),
            trajectory,
            formulation,
            coulomb,
            dt,
        }
    }

    pub fn trajectory(&self) -> &dyn Trajectory {
        self.trajectory.as_ref()
    }

    /// The rows of the hold starting at sample `k` (`qr, qdr, qddr`: the reference at
    /// `t_k`), into [`rows`](Self::rows) and [`at_rest`](Self::at_rest).
    pub fn hold(&mut self, k: usize, qr: &[f64], qdr: &[f64], qddr: &[f64]) {
        match self.formulation {
            Formulation::Paper => {
                self.pm.rows_into(&self.model, &mut self.ws, qr, qdr, qddr, self.coulomb, &mut self.acc);
                for (r, v) in self.at_rest.iter_mut().zip(qdr) {
                    *r = *v == 0.0;
                }
            }
            Formulation::Improved => self.average(k),
        }
    }

    /// The rows of the current hold (`n x p`, row-major); a caller may mask them.
    pub fn rows_mut(&mut self) -> &mut [f64] {
        &mut self.acc
    }
    pub fn rows(&self) -> &[f64] {
        &self.acc
    }
    /// Joints whose reference velocity is zero at the start of the current hold.
    pub fn at_rest(&self) -> &[bool] {
        &self.at_rest
    }

    /// Average of the rows over the hold `[t_k, t_k + T]`: Simpson on each piece between the
    /// trajectory's acceleration switches (one piece when switches fall on samples). A piece
    /// ending on a switch takes its end point as a left limit (1e-5 of the piece before it),
    /// so that the next segment's acceleration does not leak into this hold (NOTES.md, "Hold
    /// averaging"). Without a switch there, the end point is exact and is reused as the next
    /// hold's start (two evaluations of the regressor per step instead of three).
    fn average(&mut self, k: usize) {
        let t = k as f64 * self.dt;
        let t_end = (k + 1) as f64 * self.dt;
        if self.end.t == t {
            std::mem::swap(&mut self.start, &mut self.end.rows);
            for (r, v) in self.at_rest.iter_mut().zip(&self.end.qd) {
                *r = *v == 0.0;
            }
        } else {
            let [q, qd, qdd] = &mut self.ref_buf;
            self.trajectory.eval(t, q, qd, qdd);
            self.pm.rows_into(&self.model, &mut self.ws, q, qd, qdd, self.coulomb, &mut self.start);
            for (r, v) in self.at_rest.iter_mut().zip(qd.iter()) {
                *r = *v == 0.0;
            }
        }
        let switch_at_end = self.trajectory.next_switch(t_end - 1e-7, t_end + 1e-7).is_some();
        self.end.t = f64::NAN;
        self.acc.fill(0.0);
        let mut a = t;
        while a < t_end {
            let b = self.trajectory.next_switch(a, t_end).unwrap_or(t_end);
            let h = b - a;
            let scale = h / self.dt / 6.0;
            if a == t {
                for (acc, r) in self.acc.iter_mut().zip(&self.start) {
                    *acc += scale * r;
                }
            } else {
                self.add_rows_at(a, scale);
            }
            self.add_rows_at(a + 0.5 * h, 4.0 * scale);
            if b == t_end && !switch_at_end {
                self.cache_end(t_end, scale);
            } else {
                self.add_rows_at(b - 1e-5 * h, scale);
            }
            a = b;
        }
    }

    /// `acc += weight * rows(t_end)`, the rows kept for the next hold's start.
    fn cache_end(&mut self, t_end: f64, weight: f64) {
        let [q, qd, qdd] = &mut self.ref_buf;
        self.trajectory.eval(t_end, q, qd, qdd);
        self.pm.rows_into(&self.model, &mut self.ws, q, qd, qdd, self.coulomb, &mut self.end.rows);
        self.end.qd.copy_from_slice(qd);
        self.end.t = t_end;
        for (acc, r) in self.acc.iter_mut().zip(&self.end.rows) {
            *acc += weight * r;
        }
    }

    /// `acc += weight * rows(t)`.
    fn add_rows_at(&mut self, t: f64, weight: f64) {
        let [q, qd, qdd] = &mut self.ref_buf;
        self.trajectory.eval(t, q, qd, qdd);
        self.pm.rows_into(&self.model, &mut self.ws, q, qd, qdd, self.coulomb, &mut self.rows);
        for (acc, r) in self.acc.iter_mut().zip(&self.rows) {
            *acc += weight * r;
        }
    }
}
