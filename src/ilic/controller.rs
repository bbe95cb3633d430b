//! The IDIM-ILIC control loop ([GJJ] Fig. 1): CTC with `chi_hat^k`, the identifier fed every
//! period with the applied torque and the reference's hold rows, and the essential-parameter
//! update when a window ends.

use super::control_law::ControlLaw;
use super::{select_essential, ConsistentUpdate, CoulombColumn, Formulation, Guard, HoldAverager, Identifier, WindowSchedule};
use crate::control::{Controller, Ctc};
use crate::dynamics::{mass_matrix, Coulomb, Data};
use crate::error::Result;
use crate::identification::Estimation;
use crate::consistency::ConsistencyMode;
use crate::linalg::is_positive_definite;
use crate::model::Model;
use crate::parameters::ParameterModel;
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
    /// The trust region of an update (see [`Guard`](super::Guard)).
    pub trust: f64,
}

/// CTC plus online identification. The run history is the caller's: [`update`](Self::update)
/// returns each window's [`WindowRecord`].
pub struct IlicController {
    law: ControlLaw,
    hold: HoldAverager,
    ident: Identifier,
    schedule: WindowSchedule,
    guard: Guard,
    options: IlicOptions,
    /// The structure the controller's models are built on, and its parameterisation.
    model: Model,
    pm: ParameterModel,
    /// The torque fed to the identifier, the reference.
    y: Vec<f64>,
    reference: [Vec<f64>; 3],
    progress: Progress,
    /// The consistent update's state (`estimation.consistency = lmi`).
    consistent: Option<ConsistentUpdate>,
}

/// Windows solved so far, the end of the one awaiting [`IlicController::update`], and the
/// last `%sigma`.
#[derive(Default)]
struct Progress {
    solved: usize,
    pending: Option<usize>,
    last_std_pct: Option<Vec<Option<f64>>>,
}

impl IlicController {
    /// The CTC `ctc` (its parameter model and `chi_hat^0`) on `model`'s structure, following
    /// `trajectory`, identified per `options`.
    pub fn new(ctc: Ctc, model: &Model, trajectory: Box<dyn Trajectory>, options: &IlicOptions) -> Result<IlicController> {
        let pm = ctc.parameter_model().clone();
        let n = model.dof();
        let o = options.clone();
        let limit = if o.torque_limit.is_empty() { vec![f64::INFINITY; n] } else { o.torque_limit.clone() };
        let ident = Identifier::new(&pm, n, o.window, o.dt, o.lowpass, o.keep, o.estimation)?;
        let coulomb = match o.column {
            CoulombColumn::Atan => Coulomb::Smooth { alpha: o.alpha },
            CoulombColumn::Sign => Coulomb::Sign,
        };
        Ok(IlicController {
            hold: HoldAverager::new(model, &pm, trajectory, o.formulation, coulomb, o.dt),
            ident,
            schedule: WindowSchedule::new(o.window, o.update_every),
            guard: Guard::new(limit, o.settle_samples, o.trust),
            options: o,
            y: vec![0.0; n],
            reference: std::array::from_fn(|_| vec![0.0; n]),
            progress: Progress::default(),
            consistent: (options.estimation.consistency == ConsistencyMode::Lmi).then(|| ConsistentUpdate::new(model, &pm, ctc.parameters())).transpose()?,
            law: ControlLaw::new(ctc, model)?,
            model: model.clone(),
            pm,
        })
    }

    /// Current `chi_hat` and the names of its entries.
    pub fn estimates(&self) -> (&[String], &[f64]) {
        (&self.pm.names, self.law.parameters())
    }

    /// Whether a window has ended and its solve is due.
    pub fn update_pending(&self) -> bool {
        self.progress.pending.is_some()
    }

    /// `%sigma` of the last window (`None` before the first one, or per parameter when it
    /// could not be given).
    pub fn std_pct(&self) -> Option<&[Option<f64>]> {
        self.progress.last_std_pct.as_deref()
    }

    /// One period of a real robot's loop: the reference at `t` (which should be `k T`), the
    /// CTC command for the measured positions `q` into `tau`, and the identifier fed. Never
    /// solves and allocates nothing; returns true when a window has just ended, after which
    /// [`update`](Self::update) should run within a few kept samples (a lower-priority task
    /// may do it; the window is frozen, and the loop goes on with the current parameters).
    pub fn step(&mut self, t: f64, q: &[f64], tau: &mut [f64]) -> bool {
        let mut r = std::mem::take(&mut self.reference);
        {
            let [qr, qdr, qddr] = &mut r;
            self.hold.trajectory().eval(t, qr, qdr, qddr);
            self.control(q, qr, qdr, qddr, tau);
        }
        self.reference = r;
        self.update_pending()
    }

    /// Solve the window that has ended and put the essential parameters into the controller
    /// ([GJJ] section V-E); `None` when no window is pending. Its cost is the
    /// [`Identifier::solve`] and a positive-definiteness check of the inertia matrix at 16
    /// reference states of the window.
    pub fn update(&mut self) -> Option<WindowRecord> {
        let end = self.progress.pending.take()?;
        let window = self.options.window;
        self.progress.solved += 1;
        let chi = self.law.parameters().to_vec();
        let p = chi.len();
        let mut record = WindowRecord { k: self.progress.solved, start: end - window, end, estimate: chi.clone(), std_pct: vec![None; p], updated: vec![false; p], chi, torque_error_rel: None, error: None, refused: None };
        match self.ident.solve() {
            Ok(sol) => {
                let states = self.window_positions(end);
                let (model, pm) = (&self.model, &self.pm);
                let mut e = match self.consistent {
                    // Physical by construction: the selection decides only what is updated.
                    Some(_) => select_essential(&record.chi, &sol, self.options.sigma_max, |_| true),
                    None => select_essential(&record.chi, &sol, self.options.sigma_max, |chi| inertia_is_positive(model, pm, chi, &states)),
                };
                if let Some(cu) = self.consistent.as_mut() {
                    match cu.solve(model, pm, &sol, &record.chi, &e.updated) {
                        Ok(chi) => e.chi = chi,
                        Err(err) => {
                            record.error = Some(format!("window ending at t = {:.3} s: consistent update: {err}", end as f64 * self.options.dt));
                            self.progress.last_std_pct = Some(sol.std_pct.clone());
                            return Some(WindowRecord { estimate: sol.values, std_pct: sol.std_pct, torque_error_rel: Some(sol.torque_error_rel), ..record });
                        }
                    }
                }
                let refused = self.guard.refuse(&record.chi, &e.chi);
                if refused.is_none() {
                    self.law.set_parameters(&self.model, &self.pm, &e.chi);
                    record.updated = e.updated;
                    record.chi = e.chi;
                }
                self.guard.remember(sol.factor);
                record = WindowRecord { estimate: sol.values, std_pct: sol.std_pct, torque_error_rel: Some(sol.torque_error_rel), refused, ..record };
            }
            Err(e) => record.error = Some(format!("window ending at t = {:.3} s: {e}", end as f64 * self.options.dt)),
        }
        self.progress.last_std_pct = Some(record.std_pct.clone());
        Some(record)
    }

    /// Reference positions at 16 instants spread over the window ending at sample `end`.
    fn window_positions(&self, end: usize) -> Vec<Vec<f64>> {
        let (dt, window, n) = (self.options.dt, self.options.window, self.model.dof());
        let (mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n]);
        (0..16)
            .map(|s| {
                let t = (end - window) as f64 * dt + window as f64 * dt * (s as f64 + 0.5) / 16.0;
                let mut q = vec![0.0; n];
                self.hold.trajectory().eval(t, &mut q, &mut qd, &mut qdd);
                q
            })
            .collect()
    }

    /// [`step`](Self::step) with the reference at `t_k` given by the caller (a simulation
    /// that samples it itself). Allocates nothing.
    pub fn step_with_reference(&mut self, q: &[f64], qr: &[f64], qdr: &[f64], qddr: &[f64], tau: &mut [f64]) -> bool {
        self.control(q, qr, qdr, qddr, tau);
        self.update_pending()
    }

    /// One step given the reference samples: CTC command, then the identifier is fed with the
    /// applied torque and the reference's hold rows (no allocation); at the end of a window the
    /// window is frozen and an update marked pending.
    fn control(&mut self, q: &[f64], qr: &[f64], qdr: &[f64], qddr: &[f64], tau: &mut [f64]) {
        let k = self.schedule.sample();
        self.law.command(self.options.formulation, &mut self.hold, k, q, [qr, qdr, qddr], tau);
        self.y.copy_from_slice(tau);
        if self.options.rest_mask {
            self.mask_rest();
        }
        if self.guard.leave_out(k, tau) {
            // A clipped command (or the settling after one): the torque applied is not the
            // one the reference's regressor explains.
            self.y.fill(0.0);
            self.hold.entries_mut().fill(0.0);
        }
        self.ident.push_entries(&self.y, self.hold.entries());
        if self.schedule.advance() {
            self.ident.end_window();
            self.progress.pending = Some(self.schedule.sample());
        }
    }

    /// A joint whose reference velocity is zero at the start of the hold (at rest, or leaving
    /// rest: a stuck plant breaks away only within the hold): on a sticking plant its torque
    /// is then a static holding force, anywhere within +-Fc, which no parameter explains. Its
    /// sample is zeroed in Y and in W alike (Y = W chi still holds, 0 = 0), so that the
    /// low-pass cannot smear that force into the moving samples.
    fn mask_rest(&mut self) {
        for j in 0..self.y.len() {
            if self.hold.at_rest()[j] {
                self.y[j] = 0.0;
                self.hold.entries_mut()[self.law.row(j)].fill(0.0);
            }
        }
    }
}

/// Whether the model with parameters `chi` has a positive definite inertia matrix at every
/// one of `positions`.
fn inertia_is_positive(model: &Model, pm: &ParameterModel, chi: &[f64], positions: &[Vec<f64>]) -> bool {
    let Ok(m) = pm.to_model(model, chi) else { return false };
    let mut data = Data::new(&m);
    let mut scratch = data.mass.clone();
    positions.iter().all(|q| {
        let mass = mass_matrix(&m, &mut data, q);
        is_positive_definite(mass, &mut scratch) && (0..m.dof()).all(|j| mass[(j, j)] > 0.0)
    })
}

impl Controller for IlicController {
    /// One step and, at the end of a window, its update at once (the simulation's timing:
    /// the new parameters act from the next period). The window's record is dropped: a
    /// caller that keeps the history wraps the controller (see `run_ilic`).
    fn command(&mut self, q: &[f64], qr: &[f64], qdr: &[f64], qddr: &[f64], tau: &mut [f64]) {
        self.control(q, qr, qdr, qddr, tau);
        self.update();
    }
}
