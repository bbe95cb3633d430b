//! The IDIM-ILIC control loop (paper Fig. 1): CTC with `chi_hat^k`, the identifier fed every
//! period, and the essential-parameter update at the update rate.

use super::{CoulombColumn, Formulation, Identifier};
use crate::control::{Controller, Ctc};
use crate::dynamics::{Coulomb, Data};
use crate::error::Result;
use crate::identification::ParameterModel;
use crate::model::Model;
use crate::trajectory::Trajectory;

/// What one window produced.
#[derive(Debug, Clone)]
pub struct WindowRecord {
    /// 1-based window index.
    pub k: usize,
    /// Samples `[start, end)` of the window.
    pub start: usize,
    pub end: usize,
    /// The LS estimate of this window and its `%sigma`.
    pub estimate: Vec<f64>,
    pub std_pct: Vec<Option<f64>>,
    /// Whether each parameter was put into the controller.
    pub updated: Vec<bool>,
    /// `chi_hat^k`: the controller's parameters after the update.
    pub chi: Vec<f64>,
    /// `None` when the window could not be solved (no excitation): nothing was updated.
    pub torque_error_rel: Option<f64>,
}

/// How an [`IlicController`] identifies (a scenario's `[ilic]` table, in samples).
#[derive(Debug, Clone, Copy)]
pub struct IlicOptions {
    pub formulation: Formulation,
    /// Coulomb column of the identification regressor.
    pub column: CoulombColumn,
    /// `alpha` of the `atan` column.
    pub alpha: f64,
    pub sigma_max: f64,
    /// Control period [s].
    pub dt: f64,
    /// Window length and update interval, in samples.
    pub window: usize,
    pub update_every: usize,
    /// Low-pass cut-off [Hz] and one row kept every `keep` samples.
    pub lowpass: f64,
    pub keep: usize,
    /// Zero a joint's samples while its reference velocity is zero at the hold start.
    pub rest_mask: bool,
}

pub struct IlicController {
    ctc: Ctc,
    ident: Identifier,
    pm: ParameterModel,
    model: Model,
    trajectory: Box<dyn Trajectory>,
    formulation: Formulation,
    coulomb: Coulomb,
    sigma_max: f64,
    dt: f64,
    window: usize,
    update_every: usize,
    k: usize,
    data: Data,
    scratch: Vec<f64>,
    rows: Vec<f64>,
    acc: Vec<f64>,
    ref_buf: [Vec<f64>; 3],
    /// Joints whose reference velocity is zero at the start of the current hold.
    at_rest: Vec<bool>,
    rest_mask: bool,
    y_buf: Vec<f64>,
    /// Rows at the hold's start `t_k`, the feedback acceleration, and `qdd_r + fb`.
    start_rows: Vec<f64>,
    fb: Vec<f64>,
    /// Rows at the end of the previous hold, reused as this hold's start when the reference
    /// has no acceleration switch there (`end_t` is NaN otherwise).
    end_rows: Vec<f64>,
    end_qd: Vec<f64>,
    end_t: f64,
    /// `chi_hat` as a standard-parameter model (rebuilt at each update, never in a step): its
    /// mass matrix gives the CTC's feedback term `M_hat(q_r) (Kp e + Kv e_dot)`.
    ctl_model: Model,
    /// A window has ended and awaits [`update`](IlicController::update).
    pending: bool,
    window_end: usize,
    cmd_ref: [Vec<f64>; 3],
    pub windows: Vec<WindowRecord>,
    /// Errors of window solves (kept, not fatal: the controller keeps its parameters).
    pub failures: Vec<String>,
}

impl IlicController {
    /// The CTC `ctc` (its parameter model and `chi_hat^0`) on `model`'s structure, following
    /// `trajectory`, identified per `options`.
    pub fn new(ctc: Ctc, model: &Model, trajectory: Box<dyn Trajectory>, options: &IlicOptions) -> Result<IlicController> {
        let IlicOptions { formulation, column, alpha, sigma_max, dt, window, update_every, lowpass, keep, rest_mask } = *options;
        let pm = ctc.parameter_model().clone();
        let n = model.dof();
        let ident = Identifier::new(&pm, n, window, dt, lowpass, keep)?;
        let coulomb = match column {
            CoulombColumn::Atan => Coulomb::Smooth { alpha },
            CoulombColumn::Sign => Coulomb::Sign,
        };
        Ok(IlicController {
            scratch: vec![0.0; pm.scratch_len()],
            rows: vec![0.0; n * pm.len()],
            acc: vec![0.0; n * pm.len()],
            ref_buf: std::array::from_fn(|_| vec![0.0; n]),
            at_rest: vec![false; n],
            rest_mask,
            y_buf: vec![0.0; n],
            start_rows: vec![0.0; n * pm.len()],
            fb: vec![0.0; n],
            end_rows: vec![0.0; n * pm.len()],
            end_qd: vec![0.0; n],
            end_t: f64::NAN,
            ctl_model: pm.to_model(model, ctc.parameters())?,
            pending: false,
            window_end: 0,
            cmd_ref: std::array::from_fn(|_| vec![0.0; n]),
            ident,
            pm,
            ctc,
            model: model.clone(),
            trajectory,
            formulation,
            coulomb,
            sigma_max,
            dt,
            window,
            update_every: update_every.max(1),
            k: 0,
            data: Data::new(model),
            windows: Vec::new(),
            failures: Vec::new(),
        })
    }

    /// Current `chi_hat` and the names of its entries.
    pub fn estimates(&self) -> (&[String], &[f64]) {
        (&self.pm.names, self.ctc.parameters())
    }

    /// The regressor rows fed to the identifier for the hold starting at sample k.
    fn identification_rows(&mut self, qr: &[f64], qdr: &[f64], qddr: &[f64]) {
        match self.formulation {
            Formulation::Paper => {
                self.pm.rows_into(&self.model, &mut self.data, &mut self.scratch, qr, qdr, qddr, self.coulomb, &mut self.acc);
                for j in 0..qr.len() {
                    self.at_rest[j] = qdr[j] == 0.0;
                }
            }
            Formulation::Improved => {
                // Average of the rows over the hold [t_k, t_k + T]: Simpson on each piece
                // between the trajectory's acceleration switches (one piece when switches fall
                // on samples). A piece ending on a switch takes its end point as a left limit
                // (1e-5 of the piece before it): giving this hold 1/6 of the next segment's
                // acceleration biased Fv and Fc by a few 1e-3. Without a switch there, the end
                // point is exact and is reused as the next hold's start (two evaluations of
                // the regressor per step instead of three).
                let t = self.k as f64 * self.dt;
                let t_end = (self.k + 1) as f64 * self.dt;
                if self.end_t == t {
                    std::mem::swap(&mut self.start_rows, &mut self.end_rows);
                    for (r, v) in self.at_rest.iter_mut().zip(&self.end_qd) {
                        *r = *v == 0.0;
                    }
                } else {
                    let [q, qd, qdd] = &mut self.ref_buf;
                    self.trajectory.eval(t, q, qd, qdd);
                    self.pm.rows_into(&self.model, &mut self.data, &mut self.scratch, q, qd, qdd, self.coulomb, &mut self.start_rows);
                    for (r, v) in self.at_rest.iter_mut().zip(qd.iter()) {
                        *r = *v == 0.0;
                    }
                }
                let switch_at_end = self.trajectory.next_switch(t_end - 1e-7, t_end + 1e-7).is_some();
                self.end_t = f64::NAN;
                self.acc.fill(0.0);
                let mut a = t;
                while a < t_end {
                    let b = self.trajectory.next_switch(a, t_end).unwrap_or(t_end);
                    let h = b - a;
                    let scale = h / self.dt / 6.0;
                    // Start of the piece.
                    if a == t {
                        for (acc, r) in self.acc.iter_mut().zip(&self.start_rows) {
                            *acc += scale * r;
                        }
                    } else {
                        self.add_rows_at(a, scale);
                    }
                    self.add_rows_at(a + 0.5 * h, 4.0 * scale);
                    if b == t_end && !switch_at_end {
                        let [q, qd, qdd] = &mut self.ref_buf;
                        self.trajectory.eval(t_end, q, qd, qdd);
                        self.pm.rows_into(&self.model, &mut self.data, &mut self.scratch, q, qd, qdd, self.coulomb, &mut self.end_rows);
                        self.end_qd.copy_from_slice(qd);
                        self.end_t = t_end;
                        for (acc, r) in self.acc.iter_mut().zip(&self.end_rows) {
                            *acc += scale * r;
                        }
                    } else {
                        self.add_rows_at(b - 1e-5 * h, scale);
                    }
                    a = b;
                }
            }
        }
    }

    /// `acc += weight * rows(t)`.
    fn add_rows_at(&mut self, t: f64, weight: f64) {
        let [q, qd, qdd] = &mut self.ref_buf;
        self.trajectory.eval(t, q, qd, qdd);
        self.pm.rows_into(&self.model, &mut self.data, &mut self.scratch, q, qd, qdd, self.coulomb, &mut self.rows);
        for (acc, r) in self.acc.iter_mut().zip(&self.rows) {
            *acc += weight * r;
        }
    }

    /// Whether the controller model with parameters `chi` has a positive definite inertia
    /// matrix at 16 reference states of the current window.
    fn inertia_is_positive(&mut self, chi: &[f64]) -> bool {
        let Ok(m) = self.pm.to_model(&self.model, chi) else { return false };
        let mut data = Data::new(&m);
        let n = m.dof();
        for s in 0..16 {
            let t = (self.window_end - self.window) as f64 * self.dt + self.window as f64 * self.dt * (s as f64 + 0.5) / 16.0;
            let [q, qd, qdd] = &mut self.ref_buf;
            self.trajectory.eval(t, q, qd, qdd);
            let mass = crate::dynamics::mass_matrix(&m, &mut data, q);
            if nalgebra::Cholesky::new(mass.clone()).is_none() || (0..n).any(|j| !(mass[(j, j)] > 0.0)) {
                return false;
            }
        }
        true
    }

    /// Whether a window has ended and its solve is due.
    pub fn update_pending(&self) -> bool {
        self.pending
    }

    /// `%sigma` of the last solved window (`None` before the first one, or per parameter
    /// when it could not be given).
    pub fn std_pct(&self) -> Option<&[Option<f64>]> {
        self.windows.last().map(|w| w.std_pct.as_slice())
    }

    /// One period of a real robot's loop: the reference at `t` (which should be `k T`), the
    /// CTC command for the measured positions `q` into `tau`, and the identifier fed. Never
    /// solves and allocates nothing; returns true when a window has just ended, after which
    /// [`update`](Self::update) should run within a few kept samples (a lower-priority task
    /// may do it; the window is frozen, and the loop goes on with the current parameters).
    pub fn step(&mut self, t: f64, q: &[f64], tau: &mut [f64]) -> bool {
        let mut r = std::mem::take(&mut self.cmd_ref);
        {
            let [qr, qdr, qddr] = &mut r;
            self.trajectory.eval(t, qr, qdr, qddr);
            self.control(q, qr, qdr, qddr, tau);
        }
        self.cmd_ref = r;
        self.pending
    }

    /// Solve the window that has ended and put the essential parameters into the controller
    /// (section V-E); nothing when no window is pending. Its cost is the
    /// [`Identifier::solve`] and a positive-definiteness check of the inertia matrix.
    pub fn update(&mut self) {
        if !self.pending {
            return;
        }
        self.pending = false;
        match self.ident.solve() {
            Ok(sol) => {
                // Essential parameters (%sigma < sigma_max), applied in order of increasing
                // %sigma; one whose update would leave the controller's inertia matrix not
                // positive definite at the window's reference states is skipped (mixing
                // updated and kept inertial parameters can produce an unphysical model).
                let mut chi = self.ctc.parameters().to_vec();
                let p = chi.len();
                let mut order: Vec<usize> = (0..p)
                    .filter(|&i| sol.excited[i] && sol.std_pct[i].is_some_and(|s| s < self.sigma_max))
                    .collect();
                order.sort_by(|&a, &b| sol.std_pct[a].unwrap().total_cmp(&sol.std_pct[b].unwrap()));
                let mut updated = vec![false; p];
                // All at once when that is physical (one check), else one by one.
                let mut all = chi.clone();
                for &i in &order {
                    all[i] = sol.values[i];
                }
                if self.inertia_is_positive(&all) {
                    for &i in &order {
                        updated[i] = true;
                    }
                    chi = all;
                } else {
                    for i in order {
                        let previous = chi[i];
                        chi[i] = sol.values[i];
                        if self.inertia_is_positive(&chi) {
                            updated[i] = true;
                        } else {
                            chi[i] = previous;
                        }
                    }
                }
                self.ctc.set_parameters(&chi);
                if let Ok(m) = self.pm.to_model(&self.model, &chi) {
                    self.ctl_model = m;
                }
                self.windows.push(WindowRecord {
                    k: self.windows.len() + 1,
                    start: self.window_end - self.window,
                    end: self.window_end,
                    estimate: sol.values,
                    std_pct: sol.std_pct,
                    updated,
                    chi,
                    torque_error_rel: Some(sol.torque_error_rel),
                });
            }
            Err(e) => {
                self.failures.push(format!("window ending at t = {:.3} s: {e}", self.window_end as f64 * self.dt));
                let chi = self.ctc.parameters().to_vec();
                let p = chi.len();
                self.windows.push(WindowRecord {
                    k: self.windows.len() + 1,
                    start: self.window_end - self.window,
                    end: self.window_end,
                    estimate: chi.clone(),
                    std_pct: vec![None; p],
                    updated: vec![false; p],
                    chi,
                    torque_error_rel: None,
                });
            }
        }
    }
}

impl IlicController {
    /// One step given the reference samples: CTC command, then the identifier is fed with the
    /// applied torque and the reference regressor (no allocation); at the end of a window the
    /// window is frozen and an update marked pending.
    fn control(&mut self, q: &[f64], qr: &[f64], qdr: &[f64], qddr: &[f64], tau: &mut [f64]) {
        match self.formulation {
            Formulation::Paper => {
                self.ctc.command(q, qr, qdr, qddr, tau);
                self.identification_rows(qr, qdr, qddr);
            }
            Formulation::Improved => {
                // The CTC with its feed-forward averaged over the hold: the torque is held over
                // [t_k, t_k + T], and the average of IDM(q_r, qd_r, qdd_r) over that interval
                // is the constant torque that moves the plant along the reference on average;
                // sampling it at t_k leaves a tracking error of T/2 times its rate of change
                // (1e-5 relative on the TX40), which the identification then sees. So
                // tau = avg(W_r) chi_hat + M_hat(q_r(t_k)) (Kp e + Kv e_dot).
                self.ctc.feedback(q, qr, qdr, &mut self.fb);
                self.identification_rows(qr, qdr, qddr);
                let chi = self.ctc.parameters();
                let p = chi.len();
                for (i, t) in tau.iter_mut().enumerate() {
                    *t = self.acc[i * p..(i + 1) * p].iter().zip(chi).map(|(a, c)| a * c).sum();
                }
                let mass = crate::dynamics::mass_matrix(&self.ctl_model, &mut self.data, qr);
                for (i, t) in tau.iter_mut().enumerate() {
                    *t += (0..self.fb.len()).map(|j| mass[(i, j)] * self.fb[j]).sum::<f64>();
                }
            }
        }
        self.y_buf.copy_from_slice(tau);
        if self.rest_mask {
            // A joint whose reference velocity is zero at the start of the hold (at rest, or
            // leaving rest: the stuck plant breaks away only within the hold): on a sticking
            // plant its torque is then a static holding force, anywhere within +-Fc, which no
            // parameter explains. Its sample is zeroed in Y and in W alike (Y = W chi still
            // holds, 0 = 0), so the low-pass cannot smear that force into the moving samples.
            // Measured on ilic-stiction.toml: the settled bias on Fc fell from 8e-4..1.2e-3 (and
            // 2.2 % at the second window after the payload) to 6e-4..9e-4.
            let p = self.pm.len();
            for j in 0..self.y_buf.len() {
                if self.at_rest[j] {
                    self.y_buf[j] = 0.0;
                    self.acc[j * p..(j + 1) * p].fill(0.0);
                }
            }
        }
        self.ident.push(&self.y_buf, &self.acc);
        self.k += 1;
        if self.ident.is_full() && (self.k - self.window) % self.update_every == 0 {
            self.ident.end_window();
            self.window_end = self.k;
            self.pending = true;
        }
    }
}

impl Controller for IlicController {
    /// One step and, at the end of a window, its update at once (the simulation's timing:
    /// the new parameters act from the next period).
    fn command(&mut self, q: &[f64], qr: &[f64], qdr: &[f64], qddr: &[f64], tau: &mut [f64]) {
        self.control(q, qr, qdr, qddr, tau);
        self.update();
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
