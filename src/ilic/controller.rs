//! The IDIM-ILIC controller ([GJJ] Fig. 1) in one piece: the control loop's half
//! ([`IlicLoop`]) and the update's ([`WindowUpdater`]) on the caller's thread, the update run
//! by [`update`](IlicController::update) when a window has ended. [`into_halves`]
//! (IlicController::into_halves) separates them for a real controller.

use super::control_law::ControlLaw;
use super::handoff::{exchange, Job, CHECKS, JOBS};
use super::updater::UpdaterParts;
use super::{ConsistentUpdate, CoulombColumn, Formulation, HoldAverager, Identifier, IlicLoop, LeaveOut, TrustRegion, WindowSchedule, WindowUpdater};
use crate::control::{Controller, Ctc};
use crate::dynamics::Coulomb;
use crate::error::Result;
use crate::identification::Estimation;
use crate::consistency::ConsistencyMode;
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
    /// Why the window could not be solved (the controller kept its parameters).
    pub error: Option<String>,
    /// Why a solved window's update was refused (the trust region).
    pub refused: Option<String>,
}

/// How an [`IlicController`] identifies (a scenario's `[ilic]` table, in samples).
#[derive(Debug, Clone)]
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
    /// The window solve's `sigma_rho` and rank tolerance.
    pub estimation: Estimation,
    /// The drive's torque limit per joint (empty: none): clipped samples, and the
    /// `settle_samples` after them, are left out of the window.
    pub torque_limit: Vec<f64>,
    pub settle_samples: usize,
    /// The trust region of an update (see [`TrustRegion`](super::TrustRegion)).
    pub trust: f64,
    /// Samples from a window's end to the step its update acts from (0: the next step, the
    /// simulation's timing; a controller whose update runs on another thread gives it time).
    pub swap_delay: usize,
}

/// CTC plus online identification. The run history is the caller's: [`update`](Self::update)
/// returns each window's [`WindowRecord`].
pub struct IlicController {
    control: IlicLoop,
    updater: WindowUpdater,
    names: Vec<String>,
}

impl IlicController {
    /// The CTC `ctc` (its parameter model and `chi_hat^0`) on `model`'s structure, following
    /// `trajectory`, identified per `options`.
    pub fn new(ctc: Ctc, model: &Model, trajectory: Box<dyn Trajectory>, options: &IlicOptions) -> Result<IlicController> {
        let pm = ctc.parameter_model().clone();
        let n = model.dof();
        let o = options;
        let limit = if o.torque_limit.is_empty() { vec![f64::INFINITY; n] } else { o.torque_limit.clone() };
        let ident = Identifier::new(&pm, n, o.window, o.dt, o.lowpass, o.keep, o.estimation)?;
        let coulomb = match o.column {
            CoulombColumn::Atan => Coulomb::Smooth { alpha: o.alpha },
            CoulombColumn::Sign => Coulomb::Sign,
        };
        let jobs = (0..JOBS).map(|_| Job { window: ident.frozen_window(), positions: vec![0.0; CHECKS * n] }).collect();
        let (loop_end, update_end) = exchange(jobs, o.swap_delay);
        let consistent = (o.estimation.consistency == ConsistencyMode::Lmi).then(|| ConsistentUpdate::new(model, &pm, ctc.parameters())).transpose()?;
        let parts = UpdaterParts { solver: ident.solver(), trust: TrustRegion::new(o.trust), consistent, model: model.clone(), pm: pm.clone(), sigma_max: o.sigma_max, dt: o.dt, window: o.window, chi: ctc.parameters().to_vec() };
        let hold = HoldAverager::new(model, &pm, trajectory, o.formulation, coulomb, o.dt);
        let schedule = WindowSchedule::new(o.window, o.update_every);
        let control = IlicLoop::new(ControlLaw::new(ctc, model)?, hold, ident, schedule, LeaveOut::new(limit, o.settle_samples), o.formulation, o.rest_mask, (loop_end, o.swap_delay), n);
        Ok(IlicController { control, updater: WindowUpdater::new(parts, update_end), names: pm.names })
    }

    /// Current `chi_hat` and the names of its entries.
    pub fn estimates(&self) -> (&[String], &[f64]) {
        (&self.names, self.control.parameters())
    }

    /// Whether a window has ended and its solve is due.
    pub fn update_pending(&self) -> bool {
        self.control.exchange.filling() || self.updater.has_job()
    }

    /// Windows frozen and skipped, updates put in late, updates put in.
    pub fn counts(&self) -> super::SwapCounts {
        self.control.counts()
    }

    /// `%sigma` of the last window (`None` before the first one, or per parameter when it
    /// could not be given).
    pub fn std_pct(&self) -> Option<&[Option<f64>]> {
        self.updater.std_pct()
    }

    /// One period of a real robot's loop: the reference at `t` (which should be `k T`), the
    /// CTC command for the measured positions `q` into `tau`, and the identifier fed. Never
    /// solves and allocates nothing; returns true when a window has just ended, after which
    /// [`update`](Self::update) should run within a few kept samples (a lower-priority task
    /// may do it; the window is frozen, and the loop goes on with the current parameters).
    pub fn step(&mut self, t: f64, q: &[f64], tau: &mut [f64]) -> bool {
        self.control.step(t, q, tau);
        self.update_pending()
    }

    /// Solve the window that has ended and put the essential parameters into the controller
    /// ([GJJ] section V-E) once the swap delay is over; `None` when no window is pending. Its
    /// cost is the window solve and a positive-definiteness check of the inertia matrix at 16
    /// reference states of the window.
    pub fn update(&mut self) -> Option<WindowRecord> {
        self.control.finish_copy();
        let record = self.updater.poll()?;
        self.control.apply_due();
        Some(record)
    }

    /// [`step`](Self::step) with the reference at `t_k` given by the caller (a simulation
    /// that samples it itself). Allocates nothing.
    pub fn step_with_reference(&mut self, q: &[f64], qr: &[f64], qdr: &[f64], qddr: &[f64], tau: &mut [f64]) -> bool {
        self.control.step_with_reference(q, qr, qdr, qddr, tau);
        self.update_pending()
    }

    /// The control loop's half (for the control thread) and the update's (for a worker thread,
    /// [`UpdateThread`](super::UpdateThread), or a caller's poll).
    pub fn into_halves(self) -> (IlicLoop, WindowUpdater) {
        (self.control, self.updater)
    }
}

impl Controller for IlicController {
    /// One step and, at the end of a window, its update at once (the simulation's timing:
    /// the new parameters act from the next period, or after the swap delay). The window's
    /// record is dropped: a caller that keeps the history wraps the controller (see
    /// `run_ilic`).
    fn command(&mut self, q: &[f64], qr: &[f64], qdr: &[f64], qddr: &[f64], tau: &mut [f64]) {
        self.control.step_with_reference(q, qr, qdr, qddr, tau);
        self.update();
    }
}
