//! The update's half of IDIM-ILIC ([GJJ] section V-E): each frozen window solved by LS, the
//! essential parameters selected (and made physically consistent with `consistency = "lmi"`),
//! checked against the trust region, and sent back to the control loop. It may run on the
//! control thread after a step, on a worker thread ([`UpdateThread`](super::UpdateThread)), or
//! wherever the caller polls it.

use super::control_law::LawUpdate;
use super::handoff::{Job, Outcome, UpdateEnd, CHECKS};
use super::{select_essential, ConsistentUpdate, TrustRegion, WindowRecord, WindowSolution, WindowSolver};
use crate::dynamics::{mass_matrix, Data};
use crate::linalg::is_positive_definite;
use crate::model::Model;
use crate::parameters::ParameterModel;

/// Solves the windows the control loop hands over, and decides `chi_hat^(k+1)`.
pub struct WindowUpdater {
    solver: WindowSolver,
    trust: TrustRegion,
    consistent: Option<ConsistentUpdate>,
    model: Model,
    pm: ParameterModel,
    sigma_max: f64,
    dt: f64,
    window: usize,
    /// The parameters decided so far (in force once their swap is due).
    chi: Vec<f64>,
    solved: usize,
    last_std_pct: Option<Vec<Option<f64>>>,
    end: UpdateEnd,
}

/// What a [`WindowUpdater`] is built from.
pub(crate) struct UpdaterParts {
    pub(crate) solver: WindowSolver,
    pub(crate) trust: TrustRegion,
    pub(crate) consistent: Option<ConsistentUpdate>,
    pub(crate) model: Model,
    pub(crate) pm: ParameterModel,
    pub(crate) sigma_max: f64,
    pub(crate) dt: f64,
    pub(crate) window: usize,
    pub(crate) chi: Vec<f64>,
}

impl WindowUpdater {
    pub(crate) fn new(parts: UpdaterParts, end: UpdateEnd) -> WindowUpdater {
        let UpdaterParts { solver, trust, consistent, model, pm, sigma_max, dt, window, chi } = parts;
        WindowUpdater { solver, trust, consistent, model, pm, sigma_max, dt, window, chi, solved: 0, last_std_pct: None, end }
    }

    /// Solve the next window handed over, if any, and send its parameters back; its record.
    pub fn poll(&mut self) -> Option<WindowRecord> {
        let job = self.end.next_job()?;
        let (record, law) = self.update(&job);
        self.end.send(Outcome { job, law });
        Some(record)
    }

    /// Whether a window waits for its solve.
    pub fn has_job(&self) -> bool {
        self.end.has_job()
    }

    /// `%sigma` of the last window solved (`None` before the first one).
    pub fn std_pct(&self) -> Option<&[Option<f64>]> {
        self.last_std_pct.as_deref()
    }

    /// The parameterisation of `chi_hat`.
    pub fn parameter_model(&self) -> &ParameterModel {
        &self.pm
    }

    /// The parameters decided by the last update (in force once its swap is due).
    pub fn parameters(&self) -> &[f64] {
        &self.chi
    }

    /// One window: its solve, the essential parameters, the trust region; the record and
    /// the parameters to put in.
    fn update(&mut self, job: &Job) -> (WindowRecord, Option<LawUpdate>) {
        let end = job.window.end();
        self.solved += 1;
        let p = self.chi.len();
        let mut record = WindowRecord { k: self.solved, start: end - self.window, end, estimate: self.chi.clone(), std_pct: vec![None; p], updated: vec![false; p], chi: self.chi.clone(), torque_error_rel: None, error: None, refused: None };
        let t_end = end as f64 * self.dt;
        let at = |e: String| format!("window ending at t = {t_end:.3} s: {e}");
        let mut law = None;
        match self.solver.solve(&job.window) {
            Ok(sol) => {
                record.estimate.clone_from(&sol.values);
                record.std_pct.clone_from(&sol.std_pct);
                record.torque_error_rel = Some(sol.torque_error_rel);
                match self.essential(&record.chi, &sol, &job.positions) {
                    Ok(chi) => {
                        record.refused = self.trust.refuse(&record.chi, &chi.0);
                        if record.refused.is_none() {
                            law = Some(LawUpdate::build(&self.model, &self.pm, &chi.0));
                            self.chi.clone_from(&chi.0);
                            record.updated = chi.1;
                            record.chi = chi.0;
                        }
                        self.trust.remember(sol.factor);
                    }
                    Err(e) => record.error = Some(at(format!("consistent update: {e}"))),
                }
            }
            Err(e) => record.error = Some(at(e.to_string())),
        }
        self.last_std_pct = Some(record.std_pct.clone());
        (record, law)
    }

    /// The essential parameters of a solved window put into `chi` (consistent ones with the
    /// LMI update), and which were updated.
    fn essential(&mut self, chi: &[f64], sol: &WindowSolution, positions: &[f64]) -> crate::Result<(Vec<f64>, Vec<bool>)> {
        let (model, pm) = (&self.model, &self.pm);
        let e = match self.consistent {
            // Physical by construction: the selection decides only what is updated.
            Some(_) => select_essential(chi, sol, self.sigma_max, |_| true),
            None => select_essential(chi, sol, self.sigma_max, |c| inertia_is_positive(model, pm, c, positions)),
        };
        match self.consistent.as_mut() {
            Some(cu) => Ok((cu.solve(model, pm, sol, chi, &e.updated)?, e.updated)),
            None => Ok((e.chi, e.updated)),
        }
    }
}

/// Whether the model with parameters `chi` has a positive definite inertia matrix at every
/// one of the `CHECKS` `positions` (row by row).
fn inertia_is_positive(model: &Model, pm: &ParameterModel, chi: &[f64], positions: &[f64]) -> bool {
    let Ok(m) = pm.to_model(model, chi) else { return false };
    let mut data = Data::new(&m);
    let mut scratch = data.mass.clone();
    positions.chunks_exact(positions.len() / CHECKS).all(|q| {
        let mass = mass_matrix(&m, &mut data, q);
        is_positive_definite(mass, &mut scratch) && (0..m.dof()).all(|j| mass[(j, j)] > 0.0)
    })
}
