//! The regressor of the noise-free reference over one zero-order hold ([GJJ] eq. 23-24): the
//! rows that the identifier pairs with the torque held over `[t_k, t_k + T]`.
//!
//! The paper samples them at `t_k`; the improved formulation averages them over the hold
//! (Simpson, its midpoint interpolated from the rows on the sample grid where the reference
//! is smooth, and piece by piece between acceleration switches elsewhere), which removes the
//! `Fv T / (2 M)` bias on M of sampling at `t_k`.

use super::Formulation;
use crate::dynamics::Coulomb;
use crate::model::Model;
use crate::parameters::{ParameterModel, RowsWorkspace};
use crate::trajectory::Trajectory;

/// The reference's rows (their structural entries) on the sample grid `t_j = j T`, with their velocities: a ring by
/// `j mod 4`, holding the four (`j = k - 1 ..= k + 2`) that hold `k`'s quadrature reads. One new
/// grid point a step: one regressor a step.
#[derive(Debug, Clone)]
struct GridRows {
    rows: [Vec<f64>; 4],
    qd: [Vec<f64>; 4],
    sample: [Option<usize>; 4],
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
    /// Rows at one instant (Simpson's points off the grid), or the velocity-only entries at
    /// the midpoint.
    point: Vec<f64>,
    grid: GridRows,
    /// The rows of the current hold: their structural entries.
    acc: Vec<f64>,
    /// Joints whose reference velocity is zero at the start of the current hold.
    at_rest: Vec<bool>,
}

impl HoldAverager {
    pub fn new(model: &Model, pm: &ParameterModel, trajectory: Box<dyn Trajectory>, formulation: Formulation, coulomb: Coulomb, dt: f64) -> HoldAverager {
        let (n, m) = (model.dof(), pm.structure.len());
        HoldAverager {
            ws: pm.workspace(model),
            ref_buf: std::array::from_fn(|_| vec![0.0; n]),
            point: vec![0.0; m],
            grid: GridRows { rows: std::array::from_fn(|_| vec![0.0; m]), qd: std::array::from_fn(|_| vec![0.0; n]), sample: [None; 4] },
            acc: vec![0.0; m],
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
    /// `t_k`), into [`entries`](Self::entries) and [`at_rest`](Self::at_rest).
    pub fn hold(&mut self, k: usize, qr: &[f64], qdr: &[f64], qddr: &[f64]) {
        match self.formulation {
            Formulation::Paper => {
                self.pm.entries_into(&self.model, &mut self.ws, qr, qdr, qddr, self.coulomb, &mut self.acc);
                for (r, v) in self.at_rest.iter_mut().zip(qdr) {
                    *r = *v == 0.0;
                }
            }
            Formulation::Improved => self.average(k),
        }
    }

    /// The rows of the current hold, their structural entries in the order of the
    /// parameter model's `structure` (the zeros left out); a caller may mask them.
    pub fn entries_mut(&mut self) -> &mut [f64] {
        &mut self.acc
    }
    pub fn entries(&self) -> &[f64] {
        &self.acc
    }
    /// Joints whose reference velocity is zero at the start of the current hold.
    pub fn at_rest(&self) -> &[bool] {
        &self.at_rest
    }

    /// Average of the rows over the hold `[t_k, t_k + T]`, by Simpson's rule on the hold
    /// (fourth order), its midpoint rows taken from the grid where the reference is smooth
    /// over `[t_(k-1), t_(k+2)]`:
    /// - the rigid-body entries by the cubic through the four grid rows, so that Simpson's
    ///   weights give them `(13 (f_k + f_(k+1)) - f_(k-1) - f_(k+2)) / 24`, within
    ///   `11/720 T^4 |f''''|` of the average (`tests/suite/hold_quadrature.rs`);
    /// - the velocity-only entries (friction, offsets) from the midpoint velocity, the cubic
    ///   through the grid's velocities: a Coulomb term is not smooth where a velocity crosses
    ///   zero, but the velocity is: these are Simpson's own values, the velocity within
    ///   `3/128 T^4 |qd''''|` of the midpoint's.
    ///
    /// That costs one regressor a step: the grid row at `t_(k+2)`, read ahead from the known
    /// reference. Elsewhere (the first hold, and near an acceleration switch)
    /// [`simpson`](Self::simpson) evaluates the midpoint, piece by piece.
    fn average(&mut self, k: usize) {
        for j in k..=k + 2 {
            self.grid_at(j);
        }
        let now = k % 4;
        for (r, v) in self.at_rest.iter_mut().zip(&self.grid.qd[now]) {
            *r = *v == 0.0;
        }
        let smooth = k >= 1 && self.trajectory.next_switch((k - 1) as f64 * self.dt - 1e-7, (k + 2) as f64 * self.dt + 1e-7).is_none();
        if !smooth {
            self.simpson(k);
            return;
        }
        self.grid_at(k - 1);
        let (t, t_end) = (k as f64 * self.dt, (k + 1) as f64 * self.dt);
        let h = t_end - t;
        let scale = h / self.dt / 6.0;
        let mid_weight = 4.0 * scale;
        let slots = [(k + 3) % 4, now, (k + 1) % 4, (k + 2) % 4];
        // The cubic through the four grid points at the midpoint, `(9 (f_k + f_(k+1)) -
        // f_(k-1) - f_(k+2)) / 16` (times 1/16: the same number as a division by 16), under
        // Simpson's weights: `(13 (f_k + f_(k+1)) - (f_(k-1) + f_(k+2))) / 24` times `h / T`.
        let cubic = |[b, s, e, a]: [f64; 4]| (9.0 * (s + e) - (b + a)) * 0.0625;
        let (inner, outer) = (scale + mid_weight * 0.5625, mid_weight * 0.0625);
        let [before, start, end, after] = slots.map(|s| &self.grid.rows[s]);
        for (acc, (((b, s), e), a)) in self.acc.iter_mut().zip(before.iter().zip(start).zip(end).zip(after)) {
            *acc = inner * (s + e) - outer * (b + a);
        }
        let qd = &mut self.ref_buf[1];
        for (j, v) in qd.iter_mut().enumerate() {
            *v = cubic(slots.map(|s| self.grid.qd[s][j]));
        }
        // The velocity-only entries at the midpoint velocity, under the same weights.
        self.pm.velocity_entries_into(&self.model, &mut self.ws, qd, self.coulomb, &mut self.point);
        for o in self.pm.velocity_entries() {
            self.acc[o] = scale * start[o] + mid_weight * self.point[o] + scale * end[o];
        }
    }

    /// Simpson's rule on each piece of the hold between the trajectory's acceleration
    /// switches (one piece when switches fall on samples). A piece ending on a switch takes its
    /// end point as a left limit (1e-5 of the piece before it), so that the next segment's
    /// acceleration does not leak into this hold (NOTES.md, "Hold averaging"). Points on the
    /// grid come from it; others cost a regressor each.
    fn simpson(&mut self, k: usize) {
        let t = k as f64 * self.dt;
        let t_end = (k + 1) as f64 * self.dt;
        let switch_at_end = self.trajectory.next_switch(t_end - 1e-7, t_end + 1e-7).is_some();
        self.acc.fill(0.0);
        let mut a = t;
        while a < t_end {
            let b = self.trajectory.next_switch(a, t_end).unwrap_or(t_end);
            let h = b - a;
            let scale = h / self.dt / 6.0;
            if a == t {
                add(&mut self.acc, scale, &self.grid.rows[k % 4]);
            } else {
                self.add_rows_at(a, scale);
            }
            self.add_rows_at(a + 0.5 * h, 4.0 * scale);
            if b == t_end && !switch_at_end {
                add(&mut self.acc, scale, &self.grid.rows[(k + 1) % 4]);
            } else {
                self.add_rows_at(b - 1e-5 * h, scale);
            }
            a = b;
        }
    }

    /// Make the grid's slot for sample `j` hold the rows at `t_j` (a regressor, unless it
    /// already does).
    fn grid_at(&mut self, j: usize) {
        let s = j % 4;
        if self.grid.sample[s] == Some(j) {
            return;
        }
        let [q, qd, qdd] = &mut self.ref_buf;
        self.trajectory.eval(j as f64 * self.dt, q, qd, qdd);
        self.pm.entries_into(&self.model, &mut self.ws, q, qd, qdd, self.coulomb, &mut self.grid.rows[s]);
        self.grid.qd[s].copy_from_slice(qd);
        self.grid.sample[s] = Some(j);
    }

    /// `acc += weight * rows(t)`.
    fn add_rows_at(&mut self, t: f64, weight: f64) {
        let [q, qd, qdd] = &mut self.ref_buf;
        self.trajectory.eval(t, q, qd, qdd);
        self.pm.entries_into(&self.model, &mut self.ws, q, qd, qdd, self.coulomb, &mut self.point);
        add(&mut self.acc, weight, &self.point);
    }
}

/// `acc += weight * rows`.
fn add(acc: &mut [f64], weight: f64, rows: &[f64]) {
    for (a, r) in acc.iter_mut().zip(rows) {
        *a += weight * r;
    }
}
