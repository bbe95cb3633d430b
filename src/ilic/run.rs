//! Running a scenario under IDIM-ILIC and reporting every window, with IDIM-LS on the same
//! closed-loop data and windows beside it (paper Table II, Fig. 4).

use super::{CoulombColumn, Formulation, IlicController, IlicOptions, IlicSettings, WindowRecord};
use crate::control::{Controller, Ctc, EdotMode};
use crate::error::{Error, Result};
use crate::identification::{identify, Derivatives, Estimation, IdentifyOptions, Log, Processing, SigmaEstimate};
use crate::model::Model;
use crate::parameters::{FrictionModel, ParameterModel};
use crate::simulation::scenario::ControllerSpec;
use crate::simulation::{initial_parameters, PlantFriction, Scenario, SimLog, Simulation};

/// One window of an ILIC run.
#[derive(Debug, Clone)]
pub struct WindowReport {
    pub k: usize,
    pub t_end: f64,
    /// `chi_hat^k` (after this window's update), its LS estimate and `%sigma`.
    pub chi: Vec<f64>,
    pub estimate: Vec<f64>,
    pub std_pct: Vec<Option<f64>>,
    pub updated: Vec<bool>,
    /// `||e|| / ||q - mean(q)||` over the window (run under `chi_hat^(k-1)`).
    pub tracking_error_rel: f64,
    /// `None` for a window that could not be solved.
    pub torque_error_rel: Option<f64>,
    /// IDIM-LS on the same window from measured positions: `(value, %sigma)`.
    pub idim_ls: Option<Vec<(f64, Option<f64>)>>,
    /// The plant's true values at the end of the window (payload included).
    pub truth: Vec<f64>,
}

pub struct IlicRun {
    pub formulation: Formulation,
    pub names: Vec<String>,
    pub chi0: Vec<f64>,
    pub windows: Vec<WindowReport>,
    pub log: SimLog,
    pub failures: Vec<String>,
    /// Updates the trust region refused.
    pub refused: Vec<String>,
    /// Wall-clock time of the run.
    pub elapsed_s: f64,
}

fn tracking_error(log: &SimLog, range: std::ops::Range<usize>) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for j in 0..log.dof() {
        let q = &log.q[j][range.clone()];
        let mean = q.iter().sum::<f64>() / q.len() as f64;
        num += log.qr[j][range.clone()].iter().zip(q).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
        den += q.iter().map(|v| (v - mean).powi(2)).sum::<f64>();
    }
    (num / den).sqrt()
}

/// IDIM-LS on a window of the closed-loop log: positions low-passed (Butterworth 4, 100 Hz,
/// zero-phase) and moved to the hold midpoints (the torque is a zero-order hold), central
/// differences, parallel decimation by 10, rows inside the velocity dead band `v_min` left
/// out (there the sign column follows the noise of the estimated velocity), OLS.
fn idim_ls_window(plant: &Model, pm: &ParameterModel, log: &SimLog, range: std::ops::Range<usize>, dt: f64, v_min: f64) -> Option<Vec<(f64, Option<f64>)>> {
    let n = log.dof();
    let w = Log {
        source: "closed-loop window".into(),
        t: log.t[range.clone()].to_vec(),
        dt,
        q: (0..n).map(|j| log.q[j][range.clone()].to_vec()).collect(),
        qd: None,
        qdd: None,
        tau: (0..n).map(|j| log.tau[j][range.clone()].to_vec()).collect(),
        jitter: None,
    };
    let opts = IdentifyOptions {
        processing: Processing { derivatives: Derivatives::Filtered, lowpass_cutoff: Some(100.0), drop_start: Some(25), drop_end: Some(25), decimate: Some(10), min_velocity: Some(v_min.into()), hold_midpoint: true, ..Processing::default() },
        estimation: Estimation { sigma: SigmaEstimate::Unbiased, ..Estimation::default() },
        ..IdentifyOptions::default()
    };
    let id = identify(plant, pm, &w, &opts).ok()?;
    Some((0..pm.len()).map(|i| (id.solution.values[i], id.solution.std_pct(i))).collect())
}

/// The ILIC controller with the history of its windows (the simulation updates at once).
struct Recorder {
    ctrl: IlicController,
    windows: Vec<WindowRecord>,
}

impl Controller for Recorder {
    fn command(&mut self, q: &[f64], qr: &[f64], qdr: &[f64], qddr: &[f64], tau: &mut [f64]) {
        self.ctrl.step_with_reference(q, qr, qdr, qddr, tau);
        self.windows.extend(self.ctrl.update());
    }
}

/// Run a scenario under IDIM-ILIC (its `[ilic]` table, or the defaults), optionally
/// overriding the formulation; the plant is the scenario's.
pub fn run_ilic(s: &Scenario, formulation: Option<Formulation>) -> Result<IlicRun> {
    run_ilic_on(s, &s.plant.load()?, formulation)
}

/// The controller of a scenario's ILIC run on `plant`, and its parameterisation.
/// The IDIM-ILIC controller a scenario describes (its `[controller]` CTC, `[ilic]` settings
/// and trajectory) for a real loop or another simulator; `formulation` overrides the
/// scenario's.
pub fn controller_for(s: &Scenario, plant: &Model, formulation: Option<Formulation>) -> Result<IlicController> {
    let set: IlicSettings = s.ilic.clone().unwrap_or_default();
    let formulation = formulation.unwrap_or(set.formulation);
    Ok(controller(s, plant, &set, formulation)?.0)
}

fn controller(s: &Scenario, plant: &Model, set: &IlicSettings, formulation: Formulation) -> Result<(IlicController, ParameterModel, Vec<f64>)> {
    let ControllerSpec::Ctc { omega, xi, alpha, initial, .. } = &s.controller else {
        return Err(Error::setting("controller", "IDIM-ILIC needs `kind = \"ctc\"`"));
    };
    let pm = ParameterModel::new(plant, FrictionModel::Symmetric, set.offset)?;
    let chi0 = initial_parameters(&pm, plant, initial)?;
    let column = set.coulomb.unwrap_or(match (formulation, s.plant_friction) {
        (Formulation::Improved, PlantFriction::Sign) => CoulombColumn::Sign,
        _ => CoulombColumn::Atan,
    });
    let sensors = s.sensors.resolve(plant)?;
    let torque_limit: Vec<f64> = sensors.gain.iter().zip(&sensors.saturation).map(|(g, u)| (g * u).abs()).collect();
    let gains = CtcGains { omega: *omega, xi: *xi, alpha: *alpha };
    let ctrl = assemble(plant, s.trajectory(plant)?, 1.0 / s.rate, &gains, set, formulation, column, (pm.clone(), chi0.clone()), torque_limit)?;
    Ok((ctrl, pm, chi0))
}

/// The gains of the CTC an ILIC controller runs (`omega` the closed loop's natural frequency
/// [rad/s], `xi` its damping) and `alpha` of its `atan` friction compensation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CtcGains {
    pub omega: f64,
    pub xi: f64,
    pub alpha: f64,
}

/// The controller on `model`'s structure following `trajectory` at period `dt`, from the
/// parameterisation and `chi_hat^0` of `start`.
#[allow(clippy::too_many_arguments)]
pub(super) fn assemble(model: &Model, trajectory: Box<dyn crate::trajectory::Trajectory>, dt: f64, g: &CtcGains, set: &IlicSettings, formulation: Formulation, column: CoulombColumn, start: (ParameterModel, Vec<f64>), torque_limit: Vec<f64>) -> Result<IlicController> {
    set.check(1.0 / dt)?;
    let t_obs = set.t_obs.or(trajectory.period()).ok_or_else(|| Error::setting("ilic.t_obs", "needed for a trajectory without a period"))?;
    let window = (t_obs / dt).round() as usize;
    let update_every = (set.update_rate.map_or(t_obs, |f| 1.0 / f) / dt).round() as usize;
    let keep = (set.keep_every / dt).round().max(1.0) as usize;
    let edot = match formulation {
        Formulation::Paper => EdotMode::Backward,
        Formulation::Improved => EdotMode::ErrorDifference,
    };
    let (pm, chi0) = start;
    let ctc = Ctc::new(model, pm, chi0, g.omega, g.xi, g.alpha, edot, dt)?;
    let rest_mask = set.rest_mask.unwrap_or(formulation == Formulation::Improved && column == CoulombColumn::Sign);
    let estimation = set.estimation();
    // The CTC's closed loop settles in about 4 / (xi omega).
    let settle_samples = (4.0 / (g.xi * g.omega) / dt).ceil() as usize;
    let swap_delay = (set.swap_delay / dt).round() as usize;
    let options = IlicOptions { formulation, column, alpha: g.alpha, sigma_max: set.sigma_max, dt, window, update_every, lowpass: set.lowpass, keep, rest_mask, estimation, torque_limit, settle_samples, trust: set.trust, swap_delay };
    IlicController::new(ctc, model, trajectory, &options)
}

/// [`run_ilic`] on a given plant.
pub fn run_ilic_on(s: &Scenario, plant: &Model, formulation: Option<Formulation>) -> Result<IlicRun> {
    if s.log_every()? != 1 {
        return Err(Error::setting("log_rate", "an IDIM-ILIC run reports on every controller sample: leave log_rate out"));
    }
    let start = std::time::Instant::now();
    let set: IlicSettings = s.ilic.clone().unwrap_or_default();
    let formulation = formulation.unwrap_or(set.formulation);
    let dt = 1.0 / s.rate;
    let (ctrl, pm, chi0) = controller(s, plant, &set, formulation)?;
    let mut sim = Simulation::new(s, plant, Recorder { ctrl, windows: Vec::new() })?;
    sim.run(|_, _| {})?;
    let (recorder, log) = sim.into_parts();
    // Checked here: the IDIM-LS windows report a failed solve as "not solved", not an error.
    crate::identification::check_min_velocity("ilic.ls_min_velocity", set.ls_min_velocity.map(Into::into).as_ref())?;
    let v_min = set.ls_min_velocity.unwrap_or_else(|| 0.1 * log.qdr.iter().flatten().fold(0.0_f64, |a, v| a.max(v.abs())));
    let windows = recorder
        .windows
        .iter()
        .map(|w| WindowReport {
            k: w.k,
            t_end: w.end as f64 * dt,
            chi: w.chi.clone(),
            estimate: w.estimate.clone(),
            std_pct: w.std_pct.clone(),
            updated: w.updated.clone(),
            tracking_error_rel: tracking_error(&log, w.start..w.end),
            torque_error_rel: w.torque_error_rel,
            idim_ls: idim_ls_window(plant, &pm, &log, w.start..w.end, dt, v_min),
            truth: pm.values_of(&s.plant_at(plant, w.end as f64 * dt)),
        })
        .collect();
    Ok(IlicRun {
        formulation,
        names: pm.names.clone(),
        chi0,
        windows,
        failures: recorder.windows.iter().filter_map(|w| w.error.clone()).collect(),
        refused: recorder.windows.iter().filter_map(|w| w.refused.as_ref().map(|r| format!("window {}: {r}", w.k))).collect(),
        log,
        elapsed_s: start.elapsed().as_secs_f64(),
    })
}
