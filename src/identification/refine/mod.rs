//! The closed-loop methods of the school: IDIM-IV (Janot, Vandanjon, Gautier) and DIDIM
//! (Gautier, Janot, Vandanjon). Both simulate the closed loop in which the data were taken
//! (`[closed_loop]`) with the current estimate as the robot, noise-free, and build the
//! regressor `W_s` from the simulated states; then
//! - IDIM-IV: `chi = (Z' W)^-1 Z' Y` with the instruments `Z = W_s` and `W` from the measured
//!   states (the noise in `W` is not correlated with `Z`, so the bias of IDIM-LS goes);
//! - DIDIM: `chi = argmin ||Y - W_s chi||`, the measured torque on the simulated regressor (a
//!   Gauss-Newton step on the closed-loop input error).
//!
//! Each joint's rows are weighted by `1 / sigma_j` of the starting IDIM-LS fit (IDIM-WLS's
//! weights), and the loop repeats until the relative change of the parameters (scaled by their
//! columns' norms, in torque units) falls below `tolerance` with the residual norm not rising
//! by more than that fraction, or `iterations` run out (then the result says so). (BIRDy asks
//! the residual's relative change to fall below the tolerance too; on noise-free data the
//! residual falls geometrically to zero while the parameters stand still.)

mod instruments;
pub(crate) mod stage;
mod update;

use super::{Observation, ObservationMatrix};
use crate::consistency::{ConsistencyMode, Prior};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::parameters::ParameterModel;
use crate::simulation::ClosedLoop;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

pub use update::Update;

/// `[estimation] method`: the estimator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// IDIM-LS (or IDIM-WLS): least squares on the measured states (the default).
    #[default]
    Ls,
    /// IDIM-IV: instruments from the closed loop simulated with the estimate.
    Iv,
    /// DIDIM: the measured torque on the simulated closed loop's regressor.
    Didim,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Ls => "ls",
            Method::Iv => "iv",
            Method::Didim => "didim",
        }
    }
}

/// Where the iteration starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Start {
    /// The IDIM-LS estimate on the same rows (the default).
    #[default]
    Ls,
    /// The model file's own values (a prior, as BIRDy's starts).
    Model,
}

/// How IDIM-IV and DIDIM iterate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refinement {
    pub method: Method,
    /// At most this many updates (each one simulation of the closed loop). Default 20.
    pub iterations: usize,
    /// Relative change of the residual norm and of the scaled parameters below which the
    /// loop stops. Default 1e-3 (BIRDy uses 0.025).
    pub tolerance: f64,
    pub start: Start,
}

impl Default for Refinement {
    fn default() -> Self {
        Refinement { method: Method::Ls, iterations: 20, tolerance: 1e-3, start: Start::Ls }
    }
}

impl Refinement {
    pub fn check(&self) -> Result<()> {
        if !(1..=1000).contains(&self.iterations) {
            return Err(Error::setting("estimation.iterations", format!("{}: expected 1..=1000", self.iterations)));
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(Error::setting("estimation.tolerance", format!("{}: expected a relative change in (0, 1)", self.tolerance)));
        }
        Ok(())
    }
}

/// One update of the loop: its residual norm and the relative change of the parameters.
#[derive(Debug, Clone, Serialize)]
pub struct Step {
    pub residual_norm: f64,
    pub parameter_change: f64,
}

/// The result of IDIM-IV or DIDIM.
#[derive(Debug, Clone)]
pub struct Refined {
    pub method: Method,
    pub update: Update,
    /// The values the loop started from.
    pub start: Vec<f64>,
    pub steps: Vec<Step>,
    /// The parameters stopped moving (their change below the tolerance, the residual not
    /// rising); false: the iteration budget decided.
    pub converged: bool,
    /// Closed-loop simulations run (failed ones included).
    pub simulations: usize,
    /// Iterations whose estimate the closed loop could not be simulated with: their
    /// instruments came from its consistent neighbour, or from it halved back towards the
    /// last estimate simulated.
    pub projected: usize,
    pub seconds: f64,
}

/// What the loop needs besides the observation.
pub struct LoopInputs<'a> {
    pub model: &'a Model,
    pub pm: &'a ParameterModel,
    pub closed_loop: &'a ClosedLoop,
    /// Each experiment's first time stamp (where its simulation starts).
    pub t_start: &'a [f64],
    /// Per joint `1 / sigma_j`.
    pub weights: &'a [f64],
    /// The columns the data excite (the others stay at zero).
    pub excited: &'a [bool],
    /// With `consistency = "lmi"`: every update projected on the physical set.
    pub consistency: Option<&'a crate::consistency::Consistency>,
    /// The prior of a consistent projection (the model's values).
    pub prior: &'a Prior,
    /// The experiments' logs and processing (a decimated experiment's simulated regressor
    /// goes through the same decimation).
    pub logs: &'a [crate::identification::Log],
    /// Per experiment, the measured rest samples its dead band zeroes before the decimation
    /// (none when it has no such dead band): the same zeros in `W_s` at every iteration.
    pub rest: &'a [Option<Vec<Option<Vec<bool>>>>],
    pub processing: &'a crate::identification::Processing,
    pub estimation: &'a crate::identification::Estimation,
}

/// IDIM-IV or DIDIM from `start` on `obs` (its `W` held).
pub fn refine(obs: &Observation, inputs: &LoopInputs, settings: &Refinement, start: &[f64]) -> Result<Refined> {
    settings.check()?;
    let clock = std::time::Instant::now();
    let ObservationMatrix::Dense(w) = &obs.w else {
        return Err(Error::setting("estimation.method", "IDIM-IV and DIDIM need W held in memory (raise processing.observation_memory_mib or shorten the log)"));
    };
    let g: DVector<f64> = DVector::from_iterator(obs.y.len(), (0..obs.y.len()).map(|r| if obs.used[r] { inputs.weights[obs.joint[r]] } else { 0.0 }));
    let gw = DMatrix::from_fn(w.nrows(), w.ncols(), |r, c| g[r] * w[(r, c)]);
    let gy = obs.y.component_mul(&g);
    let scale: Vec<f64> = (0..w.ncols()).map(|c| gw.column(c).norm()).collect();
    let mut values = start.to_vec();
    let mut residual = update::residual_norm(settings.method, &gw, None, &gy, &values);
    let (mut steps, mut converged, mut last) = (Vec::new(), false, None::<Update>);
    let (mut simulations, mut projected, mut simulated) = (0, 0, start.to_vec());
    let mut z = DMatrix::zeros(w.nrows(), w.ncols());
    for k in 0..settings.iterations {
        simulated = simulate_near(obs, inputs, &values, last.as_ref().map(|u| (u, simulated.as_slice())), &g, &mut z, (&mut simulations, &mut projected)).map_err(|e| iteration_error(settings.method, k + 1, e))?;
        let mut up = update::solve(settings.method, &gw, &z, &gy, obs, inputs)?;
        if let Some(cons) = inputs.consistency {
            up.project(inputs.model, inputs.pm, inputs.prior, cons)?;
        }
        let r = update::residual_norm(settings.method, &gw, Some(&z), &gy, &up.values);
        let change = scaled_change(&scale, &values, &up.values);
        steps.push(Step { residual_norm: r, parameter_change: change });
        // The residual may keep falling (to zero on noise-free data) while the parameters no
        // longer move: settled when they stop moving and the residual did not rise.
        let settled = change < settings.tolerance && r <= (1.0 + settings.tolerance) * residual;
        values = up.values.clone();
        residual = r;
        last = Some(up);
        if settled {
            converged = true;
            break;
        }
    }
    let update = last.expect("one iteration at least");
    Ok(Refined { method: settings.method, simulations, projected, update, start: start.to_vec(), steps, converged, seconds: clock.elapsed().as_secs_f64() })
}

/// The simulated regressor at `values`; when the closed loop cannot be simulated there (the
/// estimate's inertia matrix is indefinite somewhere on the path, as an unconstrained estimate
/// on very noisy data can be), at the physically consistent set closest to it in the last
/// update's metric, or failing that at `values` halved back towards `simulated` (the last
/// values simulated), up to 10 times: the instruments only need a plausible closed loop near
/// the estimate, and the estimate itself stays as the method gives it.
fn simulate_near(obs: &Observation, inputs: &LoopInputs, values: &[f64], last: Option<(&Update, &[f64])>, g: &DVector<f64>, z: &mut DMatrix<f64>, counts: (&mut usize, &mut usize)) -> Result<Vec<f64>> {
    let (simulations, fallbacks) = counts;
    *simulations += 1;
    let first = match instruments::simulated_regressor(obs, inputs, values, g, z) {
        Ok(()) => return Ok(values.to_vec()),
        Err(e) => e,
    };
    let Some((up, simulated)) = last else { return Err(first) };
    *fallbacks += 1;
    let settings = inputs.consistency.map_or_else(crate::consistency::Consistency::default, |c| c.clone());
    if let Ok(near) = crate::consistency::solve(inputs.model, inputs.pm, &up.factor, values, inputs.prior, &settings) {
        *simulations += 1;
        if instruments::simulated_regressor(obs, inputs, &near.values, g, z).is_ok() {
            return Ok(near.values);
        }
    }
    let mut v = values.to_vec();
    for _ in 0..10 {
        v.iter_mut().zip(simulated).for_each(|(x, s)| *x = 0.5 * (*x + s));
        *simulations += 1;
        if instruments::simulated_regressor(obs, inputs, &v, g, z).is_ok() {
            return Ok(v);
        }
    }
    Err(first)
}

/// `||s o (b - a)|| / ||s o b||`: the step in torque units, relative.
fn scaled_change(scale: &[f64], a: &[f64], b: &[f64]) -> f64 {
    let (mut d, mut n) = (0.0, 0.0);
    for ((s, a), b) in scale.iter().zip(a).zip(b) {
        d += (s * (b - a)).powi(2);
        n += (s * b).powi(2);
    }
    if n > 0.0 { (d / n).sqrt() } else if d == 0.0 { 0.0 } else { f64::INFINITY }
}

fn iteration_error(method: Method, k: usize, e: Error) -> Error {
    let name = if method == Method::Iv { "IDIM-IV" } else { "DIDIM" };
    Error::numerical(format!("{name}, iteration {k}: the closed loop simulated with the estimate failed ({e}); start from a better estimate (estimation.start) or check [closed_loop]"))
}

/// The consistency mode's name beside the method's (`iv-lmi`).
pub fn estimate_name(method: Method, consistency: ConsistencyMode) -> String {
    match consistency {
        ConsistencyMode::Lmi => format!("{}-lmi", method.name()),
        _ => method.name().to_string(),
    }
}
