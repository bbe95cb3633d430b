//! BIRDy's Monte-Carlo protocol (`../shared/notes/birdy-protocol.md`): a closed loop
//! (a scenario: robot, reference, controller, rates), datasets drawn at each noise level
//! (encoder noise fed back into the controller, torque noise on the log), a physical start
//! drawn near the truth for each, every method on every dataset, and the figures of merit.

use super::merit::{self, MethodSummary, RunResult};
use super::starts;
use crate::consistency::ConsistencyMode;
use crate::error::{Error, Result};
use crate::identification::refine::{Method, Start};
use crate::identification::{identify, IdentifyOptions, Log, TorqueDelay, Weighting};
use crate::model::Model;
use crate::parameters::{FrictionModel, ParameterModel, ParameterSpec};
use crate::simulation::{ClosedLoop, ClosedLoopSpec, Integrator, Scenario};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The methods a study compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StudyMethod {
    /// IDIM-LS on central differences of the positions (the low-pass at 0.45 of the log's
    /// rate: no filtering of the motion band).
    Ols,
    /// IDIM-LS with idim's derived settings (noise floor, band, candidates scored).
    OlsFiltered,
    /// IDIM-WLS, unfiltered as `ols`.
    Wls,
    /// IDIM-IV (weighted per joint), instruments from the closed loop simulated with the
    /// estimate, on the derived filtering (`iv_filtered = false`: unfiltered).
    Iv,
    /// DIDIM (weighted per joint): the torque on the simulated closed loop's regressor, on the
    /// derived filtering (`didim_filtered = false`: unfiltered).
    Didim,
    /// Their physically consistent variants (every update projected by the LMI solve).
    IvLmi,
    DidimLmi,
    /// IDIM-ILIC on the same robot, reference, rate and encoder noise, with a CTC (omega
    /// 2 pi 10 rad/s, xi 0.7) in place of the PD, from the same start; the log's torque noise
    /// acts as a torque disturbance (the controller knows the torque it commands). Its last
    /// window's estimate.
    Ilic,
}

impl StudyMethod {
    pub const ALL: [StudyMethod; 8] = [StudyMethod::Ols, StudyMethod::OlsFiltered, StudyMethod::Wls, StudyMethod::Iv, StudyMethod::Didim, StudyMethod::IvLmi, StudyMethod::DidimLmi, StudyMethod::Ilic];

    pub fn name(self) -> &'static str {
        match self {
            StudyMethod::Ols => "ols",
            StudyMethod::OlsFiltered => "ols-filtered",
            StudyMethod::Wls => "wls",
            StudyMethod::Iv => "iv",
            StudyMethod::Didim => "didim",
            StudyMethod::IvLmi => "iv-lmi",
            StudyMethod::DidimLmi => "didim-lmi",
            StudyMethod::Ilic => "ilic",
        }
    }
}

/// One noise level: encoder noise (1 sigma, degrees) and torque noise on the log (N m).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Level {
    pub position_noise_deg: f64,
    pub torque_noise: f64,
}

/// A study file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    scenario: PathBuf,
    #[serde(default = "d_runs")]
    runs: usize,
    #[serde(default = "d_seed")]
    seed: u64,
    #[serde(default = "d_start_noise")]
    start_noise: f64,
    #[serde(default = "d_drop")]
    drop: usize,
    #[serde(default)]
    methods: Option<Vec<StudyMethod>>,
    #[serde(default = "d_tolerance")]
    tolerance: f64,
    #[serde(default = "d_iterations")]
    iterations: usize,
    #[serde(default = "d_integrator")]
    integrator: Integrator,
    #[serde(default = "d_iv_filtered")]
    iv_filtered: bool,
    #[serde(default = "d_didim_filtered")]
    didim_filtered: bool,
    #[serde(default)]
    torque: StudyTorque,
    #[serde(rename = "level")]
    levels: Vec<Level>,
}

fn d_runs() -> usize {
    100
}
fn d_seed() -> u64 {
    1
}
fn d_start_noise() -> f64 {
    0.15
}
fn d_drop() -> usize {
    50
}
fn d_tolerance() -> f64 {
    0.025
}
fn d_iterations() -> usize {
    10
}
/// BIRDy's: its IDIM-IV and DIDIM simulate the closed loop by Euler at the control rate
/// (the data being RK4's), a quarter of RK4's forward dynamics.
fn d_integrator() -> Integrator {
    Integrator::Euler
}
fn d_iv_filtered() -> bool {
    true
}
fn d_didim_filtered() -> bool {
    true
}

/// The torque every method regresses.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StudyTorque {
    /// The logged command of one control tick per log sample, torque noise added (BIRDy's).
    #[default]
    Logged,
    /// The PD's mean command over each log period, rebuilt from the logged readings and the
    /// reference ([`crate::control::pd_mean_command`]); the logged torque and its noise unused,
    /// the log one sample shorter.
    MeanCommand,
}

/// A loaded study: the closed loop, the truth, the parameters and the protocol's settings.
pub struct Study {
    pub scenario: Scenario,
    pub truth: Model,
    pub parameters: ParameterModel,
    pub runs: usize,
    pub seed: u64,
    /// Relative standard deviation of the starts' draw.
    pub start_noise: f64,
    /// Samples left out at each end of a log.
    pub drop: usize,
    pub methods: Vec<StudyMethod>,
    pub levels: Vec<Level>,
    /// IDIM-IV / DIDIM: the tolerance and the iteration budget (BIRDy's 2.5 % and 10), the
    /// integrator of their simulation (BIRDy's semi-implicit Euler by default; `"rk4"` replays
    /// the loop as the data were taken, which DIDIM needs to be exact on noise-free data).
    pub tolerance: f64,
    pub iterations: usize,
    pub integrator: Integrator,
    /// IDIM-IV on idim's derived filtering and decimation (true, the default: its measured
    /// `W` is otherwise noise-dominated at 1e-3 deg and the instruments weak), or unfiltered as
    /// BIRDy runs it (false).
    pub iv_filtered: bool,
    /// DIDIM on the derived filtering and decimation too (true, the default: `W_s` and `Y`
    /// decimated through the same filter, a fourteenth of the rows to factor; on 20 datasets the
    /// same e_beta at 1e-4 deg and within 6 % at 1e-3 and 1e-2 deg as unfiltered, in 0.6
    /// times the time), or unfiltered as BIRDy runs it (false).
    pub didim_filtered: bool,
    /// The logged torque (BIRDy's) or the PD's mean command over each log period.
    pub torque: StudyTorque,
}

impl Study {
    pub fn load(path: &Path) -> Result<Study> {
        let text = crate::io::bounded::read_text(path, crate::io::bounded::TEXT_LIMIT)?;
        let f: StudyFile = toml::from_str(&text).map_err(|e| Error::File { path: path.into(), message: e.to_string() })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let scenario = Scenario::load(dir.join(&f.scenario))?;
        Study::new(f, scenario).map_err(|e| e.in_config(path))
    }

    fn new(f: StudyFile, scenario: Scenario) -> Result<Study> {
        if !matches!(scenario.controller, crate::simulation::scenario::ControllerSpec::Pd { .. }) {
            return Err(Error::setting("scenario", "the study's closed loop is BIRDy's: a scenario with a `kind = \"pd\"` controller"));
        }
        if f.levels.is_empty() || f.levels.iter().any(|l| !(l.position_noise_deg >= 0.0 && l.torque_noise >= 0.0 && l.position_noise_deg.is_finite() && l.torque_noise.is_finite())) {
            return Err(Error::setting("level", "at least one [[level]] with finite, non-negative position_noise_deg and torque_noise"));
        }
        if f.runs == 0 {
            return Err(Error::setting("runs", "at least 1 dataset per level"));
        }
        if !(f.start_noise >= 0.0 && f.start_noise < 1.0) {
            return Err(Error::setting("start_noise", format!("{}: expected a relative standard deviation in [0, 1)", f.start_noise)));
        }
        crate::identification::refine::Refinement { iterations: f.iterations, tolerance: f.tolerance, ..Default::default() }.check().map_err(|e| match e {
            Error::Setting { key, message } => Error::setting(key.trim_start_matches("estimation."), message),
            other => other,
        })?;
        // The ticks of a log period, which the torque delays and the mean command count.
        scenario.log_every()?;
        let truth = scenario.plant.load()?;
        let parameters = ParameterModel::with_spec(&truth, &ParameterSpec::new(FrictionModel::Symmetric, false), &Default::default())?;
        let methods = f.methods.unwrap_or_else(|| StudyMethod::ALL.to_vec());
        Ok(Study { scenario, truth, parameters, runs: f.runs, seed: f.seed, start_noise: f.start_noise, drop: f.drop, methods, levels: f.levels, tolerance: f.tolerance, iterations: f.iterations, integrator: f.integrator, iv_filtered: f.iv_filtered, didim_filtered: f.didim_filtered, torque: f.torque })
    }

    /// The closed loop as an identification config describes it (IDIM-IV and DIDIM simulate
    /// it with the study's integrator).
    pub fn closed_loop(&self) -> ClosedLoopSpec {
        let s = &self.scenario;
        ClosedLoopSpec { rate: s.rate, trajectory: s.trajectory.clone(), controller: s.controller.clone(), substeps: s.substeps, integrator: self.integrator, plant_friction: s.plant_friction, q0: s.q0.clone() }
    }

    /// The closed loop as the data were taken (`idim simulate`'s RK4): the figures of merit's
    /// noise-free reference and the mean estimates' `d_q`, whatever the methods simulate with.
    fn data_loop(&self) -> ClosedLoopSpec {
        ClosedLoopSpec { integrator: Integrator::Rk4, ..self.closed_loop() }
    }

    fn log_rate(&self) -> f64 {
        self.scenario.log_rate.unwrap_or(self.scenario.rate)
    }
}

/// One level's figures, per method.
#[derive(Debug, Clone, Serialize)]
pub struct LevelSummary {
    pub position_noise_deg: f64,
    pub torque_noise: f64,
    pub methods: Vec<MethodSummary>,
}

/// The noise seed of dataset `run` of a level: the same for the PD loop's dataset and for
/// IDIM-ILIC's run on it.
fn dataset_seed(study: &Study, level_index: usize, run: usize) -> u64 {
    study.seed.wrapping_mul(1_000_003).wrapping_add((level_index * 100_000 + run) as u64)
}

/// The noisy dataset `run` of `level`: the closed loop with encoder noise fed back, and
/// torque noise added to the log.
fn dataset(study: &Study, level: &Level, level_index: usize, run: usize) -> Result<Log> {
    let mut s = study.scenario.clone();
    s.sensors.position_noise = vec![level.position_noise_deg.to_radians()];
    s.sensors.torque_noise = Vec::new();
    s.seed = dataset_seed(study, level_index, run);
    let sim = crate::simulation::simulate(&s)?;
    let (mut t, mut q, mut tau) = (sim.t, sim.q, sim.tau);
    match study.torque {
        StudyTorque::Logged if level.torque_noise > 0.0 => {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(s.seed ^ 0x7a0_5eed);
            let normal = Normal::new(0.0, level.torque_noise).expect("a positive standard deviation");
            tau.iter_mut().flatten().for_each(|v| *v += normal.sample(&mut rng));
        }
        StudyTorque::Logged => {}
        StudyTorque::MeanCommand => {
            tau = mean_command(study, &t, &q)?;
            t.pop();
            q.iter_mut().for_each(|x| {
                x.pop();
            });
        }
    }
    Ok(Log { source: format!("level {} run {}", level_index + 1, run + 1), dt: 1.0 / study.log_rate(), t, q, qd: None, qdd: None, tau, jitter: None })
}

/// The PD's mean command over each log period of a dataset (one fewer than its samples).
fn mean_command(study: &Study, t: &[f64], q: &[Vec<f64>]) -> Result<Vec<Vec<f64>>> {
    let s = &study.scenario;
    let pd = s.controller.pd(study.truth.dof(), 1.0 / s.rate)?;
    let reference = s.trajectory(&study.truth)?;
    crate::control::pd_mean_command(&pd, reference.as_ref(), t, q, s.log_every()?)
}

/// The identification options of `method` in this protocol (an error: a log rate that is no
/// whole fraction of the control rate, which the mean command's delay counts in ticks).
fn options(study: &Study, method: StudyMethod) -> Result<IdentifyOptions> {
    let mut o = IdentifyOptions::default();
    let p = &mut o.processing;
    p.drop_start = Some(study.drop);
    p.drop_end = Some(study.drop);
    p.threads = 1;
    // IDIM-IV and DIDIM on the filtered, decimated observation (`iv_filtered`,
    // `didim_filtered`; the simulated regressor goes through the same filter, with the measured
    // rest samples as zeros), or unfiltered as BIRDy runs them.
    let iv = matches!(method, StudyMethod::Iv | StudyMethod::IvLmi);
    let didim = matches!(method, StudyMethod::Didim | StudyMethod::DidimLmi);
    if matches!(method, StudyMethod::Ols | StudyMethod::Wls) || (didim && !study.didim_filtered) || (iv && !study.iv_filtered) {
        p.lowpass_cutoff = Some(0.45 * study.log_rate());
        p.decimate = Some(1);
        p.select = false;
    }
    // The torque is held over each control period; central differences see the motion's
    // average there: half a period of offset (DIDIM's simulated regressor has none). The
    // mean command after a sample is centred `per / 2 + 1` periods after it, for every method.
    let period = 1.0 / study.scenario.rate;
    match study.torque {
        StudyTorque::Logged if !matches!(method, StudyMethod::Didim | StudyMethod::DidimLmi) => p.torque_delay = Some(TorqueDelay::Seconds(-0.5 * period)),
        StudyTorque::Logged => {}
        StudyTorque::MeanCommand => p.torque_delay = Some(TorqueDelay::Seconds(-(0.5 * study.scenario.log_every()? as f64 + 1.0) * period)),
    }
    o.estimation.weighting = if method == StudyMethod::Ols || method == StudyMethod::OlsFiltered { Weighting::Ols } else { Weighting::Wls };
    o.refinement.method = match method {
        StudyMethod::Iv | StudyMethod::IvLmi => Method::Iv,
        StudyMethod::Didim | StudyMethod::DidimLmi => Method::Didim,
        _ => Method::Ls,
    };
    o.refinement.start = Start::Model;
    o.refinement.tolerance = study.tolerance;
    o.refinement.iterations = study.iterations;
    if matches!(method, StudyMethod::IvLmi | StudyMethod::DidimLmi) {
        // idim's consistent update as a user runs it: the prior is the start (the model's
        // values), its weight the largest within 1 % of the best consistent fit. (The best
        // consistent fit alone, `prior_weight = "minimal"`, is BIRDy's SDP: NOTES.md.)
        o.estimation.consistency = ConsistencyMode::Lmi;
    }
    o.closed_loop = Some(study.closed_loop());
    Ok(o)
}

/// Every method on dataset `run` of `level`, from one drawn start.
fn one_run(study: &Study, level: &Level, level_index: usize, run: usize) -> Result<Vec<RunResult>> {
    let log = dataset(study, level, level_index, run)?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(study.seed.wrapping_add(7919 * (level_index * 100_000 + run) as u64));
    let prior = starts::perturbed(&study.truth, study.start_noise, &mut rng)?;
    let pm = &study.parameters;
    let start = pm.values_of(&prior);
    Ok(study
        .methods
        .iter()
        .map(|m| {
            let clock = std::time::Instant::now();
            if *m == StudyMethod::Ilic {
                return match ilic_estimate(study, level, level_index, run, &start) {
                    Ok((values, windows)) => RunResult { values: Some(values), start: start.clone(), seconds: clock.elapsed().as_secs_f64(), iterations: windows, simulations: 0, budget_stopped: false, error: None },
                    Err(e) => RunResult { values: None, start: start.clone(), seconds: clock.elapsed().as_secs_f64(), iterations: 0, simulations: 0, budget_stopped: false, error: Some(format!("{} (ilic): {e}", log.source)) },
                };
            }
            match options(study, *m).and_then(|o| identify(&prior, pm, &log, &o)) {
                Ok(id) => {
                    let (iterations, simulations, budget_stopped) = id.refined.as_ref().map_or((0, 0, false), |r| (r.steps.len(), r.simulations, !r.converged));
                    RunResult { values: Some(id.values().to_vec()), start: start.clone(), seconds: clock.elapsed().as_secs_f64(), iterations, simulations, budget_stopped, error: None }
                }
                Err(e) => RunResult { values: None, start: start.clone(), seconds: clock.elapsed().as_secs_f64(), iterations: 0, simulations: 0, budget_stopped: false, error: Some(format!("{} ({}): {e}", log.source, m.name())) },
            }
        })
        .collect())
}

/// IDIM-ILIC on the study's loop with a CTC from `start`: its last window's estimate (in the
/// study's parameter order) and the windows run.
fn ilic_estimate(study: &Study, level: &Level, level_index: usize, run: usize, start: &[f64]) -> Result<(Vec<f64>, usize)> {
    use crate::simulation::scenario::{ControllerSpec, Initial};
    let pm = &study.parameters;
    let mut s = study.scenario.clone();
    s.log_rate = None;
    s.sensors.position_noise = vec![level.position_noise_deg.to_radians()];
    s.sensors.torque_noise = vec![level.torque_noise];
    s.seed = dataset_seed(study, level_index, run);
    let initial = pm.names.iter().cloned().zip(start.iter().copied()).collect();
    s.controller = ControllerSpec::Ctc { omega: 2.0 * std::f64::consts::PI * 10.0, xi: 0.7, alpha: 1000.0, edot: crate::control::EdotMode::Backward, initial: Some(Initial::Values(initial)) };
    let r = crate::ilic::run_ilic_on(&s, &study.truth, None)?;
    let last = r.windows.last().ok_or_else(|| Error::numerical("IDIM-ILIC closed no window in the run"))?;
    let values = pm.names.iter().map(|n| r.names.iter().position(|m| m == n).map_or(0.0, |i| last.chi[i])).collect();
    Ok((values, r.windows.len()))
}

/// The noise-free closed loop: its states at the log's samples, the regressor there.
struct Reference {
    t: Vec<f64>,
    q: Vec<Vec<f64>>,
    /// `W*` (all samples, every joint's rows), and its column norms.
    w: nalgebra::DMatrix<f64>,
    scale: Vec<f64>,
}

fn reference(study: &Study, cl: &ClosedLoop) -> Result<Reference> {
    let rate = study.log_rate();
    let duration = study.scenario.duration.ok_or_else(|| Error::setting("scenario.duration", "the study needs the scenario's duration"))?;
    let t: Vec<f64> = (0..(duration * rate).round() as usize).map(|k| k as f64 / rate).collect();
    let s = cl.states_at(&study.truth, 0.0, &t)?;
    let w = regressor_at(study, &s);
    let scale = (0..w.ncols()).map(|c| w.column(c).norm()).collect();
    Ok(Reference { t, q: s.q, w, scale })
}

fn regressor_at(study: &Study, s: &crate::simulation::SimulatedStates) -> nalgebra::DMatrix<f64> {
    let (model, pm) = (&study.truth, &study.parameters);
    let (n, p, k) = (model.dof(), pm.len(), s.q[0].len());
    let mut w = nalgebra::DMatrix::zeros(n * k, p);
    let mut ws = pm.workspace(model);
    let mut rows = vec![0.0; n * p];
    for i in 0..k {
        let at = |v: &Vec<Vec<f64>>| v.iter().map(|x| x[i]).collect::<Vec<f64>>();
        pm.rows_into(model, &mut ws, &at(&s.q), &at(&s.qd), &at(&s.qdd), crate::dynamics::Coulomb::Sign, &mut rows);
        for j in 0..n {
            for c in 0..p {
                w[(j * k + i, c)] = rows[j * p + c];
            }
        }
    }
    w
}

/// `d_tau` and `d_q` of a mean estimate against the noise-free closed loop; `d_q` an error
/// when the mean estimate is no robot that can be simulated.
fn mean_errors(study: &Study, cl: &ClosedLoop, r: &Reference, truth: &[f64], mean: &[f64]) -> (f64, Result<f64>) {
    let (b, bt) = (nalgebra::DVector::from_column_slice(mean), nalgebra::DVector::from_column_slice(truth));
    let d_tau = 100.0 * (&r.w * (&b - &bt)).norm() / (&r.w * &bt).norm();
    let d_q = study.parameters.to_model_with_prior(&study.truth, mean).and_then(|m| cl.states_at(&m, 0.0, &r.t)).map(|s| {
        let (mut e, mut q) = (0.0, 0.0);
        for (a, b) in s.q.iter().flatten().zip(r.q.iter().flatten()) {
            e += (a - b).powi(2);
            q += b * b;
        }
        100.0 * (e / q).sqrt()
    });
    (d_tau, d_q)
}

/// Run the study: `runs` datasets per level (the file's count when `None`), the levels
/// whose 1-based indices are in `levels` (all when empty); `progress(level, runs done)`.
pub fn run(study: &Study, runs: Option<usize>, levels: &[usize], progress: impl Fn(usize, usize) + Sync) -> Result<Vec<LevelSummary>> {
    let runs = runs.unwrap_or(study.runs);
    if let Some(l) = levels.iter().find(|l| **l == 0 || **l > study.levels.len()) {
        return Err(Error::setting("--levels", format!("{l}: the study has levels 1 to {}", study.levels.len())));
    }
    let cl = ClosedLoop::new(&study.data_loop(), &study.truth)?;
    let reference = reference(study, &cl)?;
    let truth = study.parameters.values_of(&study.truth);
    let mut out = Vec::new();
    for (li, level) in study.levels.iter().enumerate().filter(|(i, _)| levels.is_empty() || levels.contains(&(i + 1))) {
        let results = parallel_runs(runs, |r| one_run(study, level, li, r), |done| progress(li + 1, done))?;
        let methods = study
            .methods
            .iter()
            .enumerate()
            .map(|(mi, m)| {
                let per: Vec<RunResult> = results.iter().map(|r| r[mi].clone()).collect();
                let mut s = merit::summarise(m.name(), &per, &truth, &reference.scale);
                if s.converged_pct > 0.0 {
                    let (d_tau, d_q) = mean_errors(study, &cl, &reference, &truth, &s.mean);
                    s.d_tau_pct = d_tau;
                    match d_q {
                        Ok(v) => s.d_q_pct = v,
                        Err(e) => s.d_q_unavailable = Some(format!("the mean estimate cannot be simulated: {e}")),
                    }
                }
                s
            })
            .collect();
        out.push(LevelSummary { position_noise_deg: level.position_noise_deg, torque_noise: level.torque_noise, methods });
    }
    Ok(out)
}

/// `f(0..runs)` on one thread per core, in run order.
fn parallel_runs<T: Send>(runs: usize, f: impl Fn(usize) -> Result<T> + Sync, progress: impl Fn(usize) + Sync) -> Result<Vec<T>> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done = std::sync::atomic::AtomicUsize::new(0);
    let threads = crate::parallel::thread_count(0, runs);
    let mut parts: Vec<(usize, Result<T>)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let r = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        if r >= runs {
                            break mine;
                        }
                        mine.push((r, f(r)));
                        progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                    }
                })
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().expect("a study thread panicked")).collect()
    });
    parts.sort_by_key(|(r, _)| *r);
    parts.into_iter().map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_protocol_simulates_by_euler_on_the_derived_filtering_and_judges_on_the_rk4_loop() {
        let study = Study::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/birdy/study.toml")).unwrap();
        // BIRDy's integrator inside the iterations; the data's own for the figures of merit.
        assert_eq!(study.closed_loop().integrator, Integrator::Euler);
        assert_eq!(study.data_loop().integrator, Integrator::Rk4);
        for m in [StudyMethod::Iv, StudyMethod::Didim, StudyMethod::IvLmi, StudyMethod::DidimLmi, StudyMethod::OlsFiltered] {
            let o = options(&study, m).unwrap();
            assert!(o.processing.lowpass_cutoff.is_none() && o.processing.decimate.is_none(), "{m:?} on the derived filtering");
        }
        for m in [StudyMethod::Ols, StudyMethod::Wls] {
            assert_eq!(options(&study, m).unwrap().processing.decimate, Some(1), "{m:?} unfiltered");
        }
        // BIRDy's logged torque: held over a period, central differences see its middle; DIDIM's
        // simulated regressor has no offset.
        assert_eq!(study.torque, StudyTorque::Logged);
        assert_eq!(options(&study, StudyMethod::Ols).unwrap().processing.torque_delay, Some(TorqueDelay::Seconds(-1e-4)));
        assert_eq!(options(&study, StudyMethod::Didim).unwrap().processing.torque_delay, None);
        // The mean command over ticks 1..=5 after a sample is centred 3.5 periods after it.
        let mean = Study { torque: StudyTorque::MeanCommand, ..Study::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/birdy/study.toml")).unwrap() };
        for m in StudyMethod::ALL {
            let d = options(&mean, m).unwrap().processing.torque_delay;
            assert!(matches!(d, Some(TorqueDelay::Seconds(s)) if (s + 7e-4).abs() < 1e-15), "{m:?}: {d:?}");
        }
        let unfiltered = Study { didim_filtered: false, iv_filtered: false, ..study };
        for m in [StudyMethod::Iv, StudyMethod::Didim] {
            assert_eq!(options(&unfiltered, m).unwrap().processing.decimate, Some(1), "{m:?} unfiltered as BIRDy");
        }
    }
}
