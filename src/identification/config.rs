//! The identification config (TOML): what to run on (model, data, columns, gains) and how
//! (processing, estimation, base-parameter options). The file's tables are read into typed
//! settings, checked where they are read, and resolved once into [`IdentifyConfig`]. Every
//! setting has a default; the defaults reproduce MATLAB's processing.

pub use super::experiment::{Columns, Gain, Gains};
use super::experiment::{display_name, DataSide, Experiment};
use crate::base::{BaseOptions, Pivoting};
use crate::consistency::{Consistency, ConsistencyMode};
use crate::error::{Error, Result};
use crate::model::{Model, ModelSource, TransmissionFile};
use crate::parameters::{DriveOverride, DriveTerms, FrictionModel, ParameterSpec};
use std::collections::BTreeMap;
use crate::signal::{DecimateOffset, Padding};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Where velocities and accelerations come from.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Derivatives {
    /// Low-pass the positions zero-phase, then central differences (the "band-pass filter").
    Filtered,
    /// Use logged velocity and acceleration columns as they are.
    Logged,
    /// A logged velocity (column `qd`), low-passed like the positions, and the acceleration
    /// by central differences of it.
    LoggedVelocity,
}

/// A shift of the torque channel against the positions.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum TorqueDelay {
    /// The torque lags the positions by this many seconds (negative: leads).
    Seconds(f64),
    /// `"auto"`: the delay minimising the LS residual over `±torque_delay_max`.
    Auto(AutoDelay),
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum AutoDelay {
    Auto,
}

/// How a log becomes the sampled and filtered system `Y = W chi` ([GJJ] section III).
/// Settings left out (`None`) are derived from each experiment's data (see `settle`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Processing {
    /// Default `filtered`.
    pub derivatives: Derivatives,
    /// Butterworth order of the position low-pass. Default 4.
    pub lowpass_order: usize,
    /// Cut-off of the position low-pass in Hz. Default: 10 times the excitation band.
    pub lowpass_cutoff: Option<f64>,
    /// Samples dropped at the start and the end after differentiation. Default: the
    /// transients of the filters (MATLAB's EMPS benchmark: 49 and 0).
    pub drop_start: Option<usize>,
    pub drop_end: Option<usize>,
    /// Parallel decimation factor applied to Y and every column of W; 1 = none. Default: the
    /// largest that keeps the low-pass band (at most 13).
    pub decimate: Option<usize>,
    /// filtfilt edge padding: `matlab` (3 (nfilt - 1), default) or `scipy` (3 nfilt).
    pub padding: Padding,
    /// Samples kept by decimate: `matlab` (default) or `scipy`.
    pub decimate_offset: DecimateOffset,
    /// Sampling period in s. Default: (t_last - t_first) / (N - 1).
    pub dt: Option<f64>,
    /// Velocity dead band: rows of a joint whose decimated estimated velocity is below this
    /// (joint units per s) are left out; 0 = none. Default, when a Coulomb term is identified:
    /// 2 % of each joint's peak speed, or the speed the low-pass smears into a joint stuck at
    /// a reversal when that is more ([`super::dead_band`]).
    pub min_velocity: Option<DeadBand>,
    /// The derived dead band (`min_velocity` left out, a Coulomb term identified) as a share
    /// of each joint's peak speed. Default 0.02, and the selection (`select`) scores 0.01 and
    /// 0.05 beside it; a joint whose low-pass smears more into its rests at the reversals
    /// gets that instead ([`super::dead_band`]).
    pub dead_band_fraction: Option<f64>,
    /// Where the dead band acts: `before-decimation` (the default) zeroes a joint's samples in
    /// the band in `Y` and its rows of `W` alike at the full rate, before the parallel filter;
    /// `after-decimation` only leaves out the decimated rows in the band, after the filter has
    /// smeared the unexplained rest forces there into the moving rows around them.
    pub dead_band_stage: Option<DeadBandStage>,
    /// The logged torque is a zero-order-hold command held over `[t_k, t_k + T]` (a digital
    /// controller's log): the positions are moved to the hold midpoints `t_k + T/2` before
    /// differentiation. Without it, sampling the state at `t_k` biases M by about `Fv T / 2`.
    /// Default false.
    pub hold_midpoint: bool,
    /// Choose the cut-off and the decimation the config leaves out among candidates around the
    /// rules' settings, by how well each candidate's estimates predict held-back data
    /// (contiguous spans of the estimation experiments, or the `[[validate]]` ones). Default
    /// true; false keeps the rules' settings (one observation instead of five).
    pub select: bool,
    /// Resample every channel onto a uniform grid at this rate [Hz] (irregular time stamps):
    /// positions by a natural cubic spline, torques and logged rates linearly.
    pub resample: Option<f64>,
    /// Shift of the torque channel against the positions: seconds, or `"auto"`.
    pub torque_delay: Option<TorqueDelay>,
    /// The bracket of `torque_delay = "auto"` [s]. Default 0.02.
    pub torque_delay_max: f64,
    /// Threads that build and filter the observation rows; 0 = one per core (the default).
    /// The result is the same bit for bit whatever the count (each thread owns whole rows or
    /// whole columns). 1 for many identifications side by side (a fleet).
    pub threads: usize,
    /// Memory for the full-rate regressor series [MiB]. A log whose series need more (an
    /// hour at 1 kHz on six joints needs 4.4 GiB) is processed in blocks of time, each block
    /// computed twice: the same result bit for bit, in 1.1x the time for that hour at the
    /// default (1.5x with blocks of a few thousand samples, from a budget of 16). Default 256.
    pub series_memory_mib: usize,
    /// Memory for the decimated observation matrix `W` [MiB]. Above it (`W` of a 24-joint
    /// hour at 1 kHz decimated by 20 is 9 GiB) `W` is never held: its rows go through the QR
    /// block by block as they are decimated, and only each joint's triangular factor is kept
    /// (the result agrees to round-off, not bit for bit). The estimate `W chi` for the report
    /// then costs one more pass over the log; `torque_delay = "auto"` is refused (its scan
    /// needs `W`; a delay in seconds works). 0: never hold `W`. Default 1024.
    pub observation_memory_mib: usize,
}

/// The default of `processing.series_memory_mib`.
pub const SERIES_MEMORY_MIB: usize = 256;
/// The default of `processing.observation_memory_mib`.
pub const OBSERVATION_MEMORY_MIB: usize = 1024;

impl Default for Processing {
    fn default() -> Self {
        Processing {
            derivatives: Derivatives::Filtered,
            lowpass_order: 4,
            lowpass_cutoff: None,
            drop_start: None,
            drop_end: None,
            decimate: None,
            padding: Padding::Matlab,
            decimate_offset: DecimateOffset::Matlab,
            dt: None,
            min_velocity: None,
            dead_band_fraction: None,
            dead_band_stage: None,
            hold_midpoint: false,
            select: true,
            resample: None,
            torque_delay: None,
            torque_delay_max: 0.02,
            threads: 0,
            series_memory_mib: SERIES_MEMORY_MIB,
            observation_memory_mib: OBSERVATION_MEMORY_MIB,
        }
    }
}

impl Processing {
    /// Check every setting (`processing.*` keys named in the errors).
    pub fn check(&self) -> Result<()> {
        if self.lowpass_order == 0 || self.lowpass_order > 12 {
            return Err(Error::setting("processing.lowpass_order", "expected 1..=12"));
        }
        if let Some(fc) = self.lowpass_cutoff {
            if !(fc > 0.0 && fc.is_finite()) {
                return Err(Error::setting("processing.lowpass_cutoff", "must be a positive frequency in Hz"));
            }
        }
        if self.decimate == Some(0) {
            return Err(Error::setting("processing.decimate", "must be at least 1"));
        }
        for (key, v) in [("processing.dt", self.dt), ("processing.resample", self.resample)] {
            if let Some(x) = v {
                if !(x > 0.0 && x.is_finite()) {
                    return Err(Error::setting(key, format!("{x}: must be positive and finite")));
                }
            }
        }
        if let Some(TorqueDelay::Seconds(d)) = self.torque_delay {
            if !d.is_finite() {
                return Err(Error::setting("processing.torque_delay", format!("{d}: expected seconds or \"auto\"")));
            }
        }
        if let Some(f) = self.dead_band_fraction {
            if !(f > 0.0 && f < 1.0) {
                return Err(Error::setting("processing.dead_band_fraction", format!("{f:?}: expected a share of the peak speed between 0 and 1")));
            }
        }
        if self.dead_band_stage == Some(DeadBandStage::BeforeDecimation) && self.torque_delay.is_some() {
            return Err(Error::setting("processing.dead_band_stage", "\"before-decimation\" zeroes the rest samples of Y and W at the same instants, and a torque_delay shifts Y against W: use \"after-decimation\" with a torque delay (or leave the key out)"));
        }
        if !(self.torque_delay_max > 0.0 && self.torque_delay_max.is_finite()) {
            return Err(Error::setting("processing.torque_delay_max", format!("{}: must be positive", self.torque_delay_max)));
        }
        if self.threads > MAX_THREADS {
            return Err(Error::setting("processing.threads", format!("{}: expected 0 (one per core) to {MAX_THREADS}", self.threads)));
        }
        if self.series_memory_mib == 0 || self.series_memory_mib > 1 << 30 {
            return Err(Error::setting("processing.series_memory_mib", format!("{}: expected 1 to {} MiB", self.series_memory_mib, 1usize << 30)));
        }
        if self.observation_memory_mib > 1 << 30 {
            return Err(Error::setting("processing.observation_memory_mib", format!("{}: expected 0 (never hold W) to {} MiB", self.observation_memory_mib, 1usize << 30)));
        }
        check_min_velocity("processing.min_velocity", self.min_velocity.as_ref())
    }
}

/// The most threads `processing.threads` takes.
pub const MAX_THREADS: usize = 1024;

/// Where the velocity dead band acts (see [`Processing::dead_band_stage`]).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum DeadBandStage {
    BeforeDecimation,
    AfterDecimation,
}

/// A velocity dead band: one speed for every joint, or one per joint (joint units per s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum DeadBand {
    All(f64),
    PerJoint(Vec<f64>),
}

impl From<f64> for DeadBand {
    fn from(v: f64) -> Self {
        DeadBand::All(v)
    }
}

impl DeadBand {
    /// One speed per joint of `n`.
    pub fn per_joint(&self, n: usize, key: &str) -> Result<Vec<f64>> {
        match self {
            DeadBand::All(v) => Ok(vec![*v; n]),
            DeadBand::PerJoint(v) if v.len() == n => Ok(v.clone()),
            DeadBand::PerJoint(v) => Err(Error::setting(key, format!("{} speeds for {n} joints", v.len()))),
        }
    }
    fn values(&self) -> &[f64] {
        match self {
            DeadBand::All(v) => std::slice::from_ref(v),
            DeadBand::PerJoint(v) => v,
        }
    }
}

/// A velocity dead band must be finite speeds >= 0 (`key` names the setting).
pub(crate) fn check_min_velocity(key: &str, v: Option<&DeadBand>) -> Result<()> {
    match v.and_then(|b| b.values().iter().find(|v| !(**v >= 0.0 && v.is_finite()))) {
        Some(v) => Err(Error::setting(key, format!("{v}: expected a finite speed >= 0"))),
        None => Ok(()),
    }
}

/// Estimate of the noise standard deviation `sigma_rho`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum SigmaEstimate {
    /// Paper eq. 8: `||Y - W chi||^2 / (r - b)`.
    Unbiased,
    /// MATLAB `std(e)`: sample standard deviation of the residual (mean removed, r - 1),
    /// as the EMPS benchmark computed it.
    MatlabStd,
}

/// Row weighting.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Weighting {
    /// Ordinary least squares.
    Ols,
    /// IDIM-WLS: rows of joint j weighted by `1 / sigma_j` from a first OLS pass.
    Wls,
}

/// How the least squares is solved and its uncertainty estimated ([GJJ] eq. 7-10), for
/// IDIM-LS and for the IDIM-ILIC window solve alike.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimation {
    pub sigma: SigmaEstimate,
    pub weighting: Weighting,
    /// A parameter is "not excited" by the data when its unit-norm column of W keeps less
    /// than this fraction outside the span of the others.
    pub rank_tol: f64,
    /// Warn about parameters whose `%sigma` exceeds this, and a condition number above
    /// `condition_bound`.
    pub std_pct_bound: f64,
    pub condition_bound: f64,
    /// Constrain the estimate to the physical set (`"lmi"`), or not (`"none"`).
    pub consistency: ConsistencyMode,
}

impl Default for Estimation {
    /// IDIM-LS's defaults: MATLAB's `std(e)` (as the EMPS benchmark), OLS; a parameter whose
    /// unit-norm column keeps less than 1e-3 outside the others' span is confounded on this
    /// log (real logs keep 0.04 to 0.4: NOTES.md, "Rank decisions"); warnings above 30 %σ
    /// and a condition number of 1e4.
    fn default() -> Self {
        Estimation { sigma: SigmaEstimate::MatlabStd, weighting: Weighting::Ols, rank_tol: 1e-3, std_pct_bound: 30.0, condition_bound: 1e4, consistency: ConsistencyMode::None }
    }
}

impl Estimation {
    /// Check the settings (`prefix` names the table, e.g. `estimation` or `ilic`).
    pub fn check(&self, prefix: &str) -> Result<()> {
        if !(self.rank_tol > 0.0 && self.rank_tol < 1.0) {
            return Err(Error::setting(format!("{prefix}.rank_tol"), "must be in (0, 1)"));
        }
        for (key, v) in [("std_pct_bound", self.std_pct_bound), ("condition_bound", self.condition_bound)] {
            if !(v > 0.0) {
                return Err(Error::setting(format!("{prefix}.{key}"), format!("{v}: must be positive")));
            }
        }
        Ok(())
    }
}

/// The options of one IDIM-LS run: how the data is processed and how the LS is solved.
#[derive(Debug, Clone, Default)]
pub struct IdentifyOptions {
    pub processing: Processing,
    pub estimation: Estimation,
    /// The regulariser and bounds of a consistent estimate (`[consistency]`).
    pub consistency: Consistency,
    /// The estimator (`[estimation] method`) and, for IDIM-IV and DIDIM, how they iterate.
    pub refinement: super::refine::Refinement,
    /// The closed loop the data were taken in (`[closed_loop]`), for IDIM-IV and DIDIM.
    pub closed_loop: Option<crate::simulation::ClosedLoopSpec>,
}

/// `drive = { Ia = .., Fv = .., Fc = .., OFF = .. }`: the drive terms of every joint (absent
/// keys keep their defaults).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct DriveTable {
    #[serde(rename = "Ia", default)]
    ia: Option<bool>,
    #[serde(rename = "Fv", default)]
    fv: Option<bool>,
    #[serde(rename = "Fc", default)]
    fc: Option<bool>,
    #[serde(rename = "OFF", default)]
    off: Option<bool>,
}

/// The `[estimation]` table: the parameter set and the LS settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct EstimationTable {
    /// Default `symmetric`.
    friction: FrictionModel,
    /// Identify an offset per joint. Default true.
    offset: bool,
    /// Drive terms of every joint (override `offset` and `friction = "none"`).
    drive: Option<DriveTable>,
    /// Per-joint departures: `[[estimation.joint]] joint = 3, Ia = false`.
    joint: Vec<DriveOverride>,
    /// Default `matlab-std`, as the EMPS benchmark; `unbiased` is eq. 8.
    sigma: SigmaEstimate,
    /// Default `ols`; `wls` for several joints.
    weighting: Weighting,
    /// Default 1e-3.
    rank_tol: f64,
    /// Warning bounds. Defaults 30 and 1e4.
    std_pct_bound: f64,
    condition_bound: f64,
    /// Default `"none"`; `"lmi"` for a physically consistent estimate ([consistency] table).
    consistency: ConsistencyMode,
    /// `"ls"` (default), `"iv"` or `"didim"` (with a `[closed_loop]` table).
    method: super::refine::Method,
    /// IDIM-IV / DIDIM: at most this many updates (default 20), the relative change that
    /// stops them (default 1e-3; BIRDy uses 0.025), and the start (`"ls"`, default, or `"model"`).
    iterations: usize,
    tolerance: f64,
    start: super::refine::Start,
}

impl Default for EstimationTable {
    fn default() -> Self {
        let e = Estimation::default();
        let r = super::refine::Refinement::default();
        EstimationTable { friction: FrictionModel::Symmetric, offset: true, drive: None, joint: Vec::new(), sigma: e.sigma, weighting: e.weighting, rank_tol: e.rank_tol, std_pct_bound: e.std_pct_bound, condition_bound: e.condition_bound, consistency: e.consistency, method: r.method, iterations: r.iterations, tolerance: r.tolerance, start: r.start }
    }
}

impl EstimationTable {
    fn parameter_spec(&self, known: &BTreeMap<String, f64>) -> ParameterSpec {
        let mut spec = ParameterSpec::new(self.friction, self.offset);
        if let Some(d) = self.drive {
            let all = spec.drive;
            spec.drive = DriveTerms { ia: d.ia.unwrap_or(all.ia), fv: d.fv.unwrap_or(all.fv), fc: d.fc.unwrap_or(all.fc), off: d.off.unwrap_or(all.off) };
        }
        spec.joints = self.joint.clone();
        spec.known = known.iter().map(|(k, v)| (k.clone(), *v)).collect();
        spec
    }
}

/// `[[data]]` (or `[[validate]]`): one experiment.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ExperimentTable {
    #[serde(default)]
    name: Option<String>,
    /// One file with every channel.
    #[serde(default)]
    file: Option<PathBuf>,
    /// Positions and torques in separate files (or the same).
    #[serde(default)]
    positions: Option<PathBuf>,
    #[serde(default)]
    torques: Option<PathBuf>,
    /// Sampling rate [Hz] for files without a time column.
    #[serde(default)]
    rate: Option<f64>,
    /// `[start, end]` seconds: only this part of the log.
    #[serde(default)]
    span: Option<[f64; 2]>,
}

/// `data = "file"`, or `[[data]]` tables.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum DataField {
    One(PathBuf),
    Many(Vec<ExperimentTable>),
}

impl DataField {
    /// The experiments, paths relative to `dir`; `key` names the field in errors.
    fn resolve(&self, dir: &Path, key: &str) -> Result<Vec<Experiment>> {
        let resolve = |p: &PathBuf| if p.is_relative() { dir.join(p) } else { p.clone() };
        match self {
            DataField::One(p) => Ok(vec![Experiment::file(resolve(p))]),
            DataField::Many(tables) => tables
                .iter()
                .enumerate()
                .map(|(i, t)| {
                    let at = format!("{key}[{i}]");
                    let (positions, torques) = match (&t.file, &t.positions, &t.torques) {
                        (Some(f), None, None) => (resolve(f), resolve(f)),
                        (None, Some(p), Some(q)) => (resolve(p), resolve(q)),
                        (None, Some(p), None) => (resolve(p), resolve(p)),
                        _ => return Err(Error::setting(at, "give `file`, or `positions` and `torques` (not both kinds)")),
                    };
                    if let Some(r) = t.rate {
                        if !(r > 0.0 && r.is_finite()) {
                            return Err(Error::setting(format!("{at}.rate"), format!("{r}: expected a positive sampling rate in Hz")));
                        }
                    }
                    if let Some([a, b]) = t.span {
                        if !(a.is_finite() && b.is_finite() && a < b) {
                            return Err(Error::setting(format!("{at}.span"), format!("[{a}, {b}]: expected [start, end] seconds with start < end")));
                        }
                    }
                    let name = t.name.clone().unwrap_or_else(|| if tables.len() == 1 { display_name(&positions) } else { format!("{} #{}", display_name(&positions), i + 1) });
                    Ok(Experiment { name, positions, torques, rate: t.rate, span: t.span })
                })
                .collect(),
        }
    }
}

/// The config's `[transmission]`: the model's transmission (or one for a URDF) and the side
/// the logs were recorded on.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct TransmissionTable {
    #[serde(default)]
    ratio: Option<Vec<f64>>,
    #[serde(default)]
    coupling: Vec<[f64; 3]>,
    #[serde(default)]
    q_offset: Option<Vec<f64>>,
    #[serde(default)]
    motor: Vec<toml::Value>,
    #[serde(default)]
    data_side: DataSide,
}

impl TransmissionTable {
    fn resolve(&self) -> Result<Option<TransmissionFile>> {
        let Some(ratio) = &self.ratio else {
            if !self.coupling.is_empty() || self.q_offset.is_some() || !self.motor.is_empty() {
                return Err(Error::setting("transmission.ratio", "needed with `coupling`, `q_offset` or `motor`"));
            }
            return Ok(None);
        };
        let motor = self.motor.iter().map(|m| m.clone().try_into().map_err(|e: toml::de::Error| Error::setting("transmission.motor", e.to_string()))).collect::<Result<Vec<_>>>()?;
        Ok(Some(TransmissionFile { ratio: ratio.clone(), coupling: self.coupling.clone(), q_offset: self.q_offset.clone(), motor }))
    }
}

/// The `[base]` table: how the base parameters are found ([`BaseOptions`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct BaseTable {
    states: usize,
    seed: u64,
    tol: f64,
    pivoting: Pivoting,
}

impl Default for BaseTable {
    fn default() -> Self {
        let b = BaseOptions::default();
        BaseTable { states: b.states, seed: b.seed, tol: b.tol, pivoting: b.pivoting }
    }
}

impl BaseTable {
    fn resolve(&self) -> Result<BaseOptions> {
        if self.states == 0 || self.states > 100_000 {
            return Err(Error::setting("base.states", format!("{}: expected 1..=100000", self.states)));
        }
        if !(self.tol > 0.0 && self.tol < 1.0) {
            return Err(Error::setting("base.tol", format!("{}: must be in (0, 1)", self.tol)));
        }
        Ok(BaseOptions { states: self.states, seed: self.seed, tol: self.tol, pivoting: self.pivoting, ..BaseOptions::default() })
    }
}

/// The config file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConfigFile {
    model: ModelSource,
    #[serde(default)]
    data: Option<DataField>,
    #[serde(default)]
    validate: Option<DataField>,
    #[serde(default)]
    transmission: TransmissionTable,
    #[serde(default)]
    known: BTreeMap<String, f64>,
    #[serde(default)]
    columns: Columns,
    #[serde(default)]
    gains: Gains,
    #[serde(default)]
    processing: Processing,
    #[serde(default)]
    estimation: EstimationTable,
    #[serde(default)]
    base: BaseTable,
    #[serde(default)]
    consistency: Consistency,
    #[serde(default)]
    closed_loop: Option<crate::simulation::ClosedLoopSpec>,
}

/// A resolved identification config: paths relative to the config file made absolute,
/// settings checked.
#[derive(Debug, Clone)]
pub struct IdentifyConfig {
    pub model: ModelSource,
    /// A transmission for the model (overriding its own), and the side logs were recorded on.
    pub transmission: Option<TransmissionFile>,
    pub data_side: DataSide,
    /// Estimation experiments (CSV or MAT), each processed on its own, then stacked.
    pub data: Vec<Experiment>,
    /// Cross-validation experiments, processed the same way.
    pub validate: Vec<Experiment>,
    pub columns: Columns,
    pub gains: Gains,
    /// The parameter vector: friction model, drive terms, known parameters.
    pub parameters: ParameterSpec,
    /// How the base parameters are found.
    pub base: BaseOptions,
    pub options: IdentifyOptions,
}

impl IdentifyConfig {
    pub fn load(path: impl AsRef<Path>) -> Result<IdentifyConfig> {
        let path = path.as_ref();
        let text = crate::io::bounded::read_text(path, crate::io::bounded::TEXT_LIMIT)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::parse(&text, dir).map_err(|e| e.in_config(path))
    }

    /// A config from TOML text whose relative paths are relative to `dir`.
    pub fn parse(text: &str, dir: &Path) -> Result<IdentifyConfig> {
        let file: ConfigFile = toml::from_str(text).map_err(|e| Error::File { path: "<config>".into(), message: e.to_string() })?;
        file.processing.check()?;
        let e = &file.estimation;
        let estimation = Estimation { sigma: e.sigma, weighting: e.weighting, rank_tol: e.rank_tol, std_pct_bound: e.std_pct_bound, condition_bound: e.condition_bound, consistency: e.consistency };
        file.consistency.check()?;
        estimation.check("estimation")?;
        let refinement = super::refine::Refinement { method: e.method, iterations: e.iterations, tolerance: e.tolerance, start: e.start };
        refinement.check()?;
        let closed_loop = file.closed_loop.map(|c| c.resolved(dir)).transpose()?;
        if refinement.method != super::refine::Method::Ls && closed_loop.is_none() {
            return Err(Error::setting("estimation.method", format!("\"{}\" simulates the closed loop the data were taken in: describe it in a [closed_loop] table (rate, trajectory, controller)", refinement.method.name())));
        }
        Ok(IdentifyConfig {
            model: file.model.resolved(dir),
            transmission: file.transmission.resolve()?,
            data_side: file.transmission.data_side,
            data: file.data.as_ref().map_or(Ok(Vec::new()), |d| d.resolve(dir, "data"))?,
            validate: file.validate.as_ref().map_or(Ok(Vec::new()), |d| d.resolve(dir, "validate"))?,
            columns: file.columns,
            gains: file.gains,
            parameters: e.parameter_spec(&file.known),
            base: file.base.resolve()?,
            options: IdentifyOptions { processing: file.processing, estimation, consistency: file.consistency, refinement, closed_loop },
        })
    }

    /// The model with the config's transmission applied.
    pub fn load_model(&self) -> Result<Model> {
        let model = self.model.load()?;
        match &self.transmission {
            Some(t) => t.apply(&model, "transmission"),
            None => Ok(model),
        }
    }
}
