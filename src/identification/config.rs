//! The identification config (TOML): model, data, column mapping, gains and processing.
//! Every setting has a default; the defaults reproduce MATLAB's processing.

use crate::error::{Error, Result};
use crate::signal::{DecimateOffset, Padding};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A drive gain: a number, or the name of a scalar variable (MAT) / column-free constant.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Gain {
    Value(f64),
    Variable(String),
}

/// Names of the columns (CSV) or variables (MAT) holding the signals.
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Columns {
    /// Time stamps. Default `t`.
    #[serde(default)]
    pub t: Option<String>,
    /// Joint positions. Default `q1..qn`.
    #[serde(default)]
    pub q: Option<Vec<String>>,
    /// Joint velocities, for `derivatives = "logged"`. Default `qd1..qdn`.
    #[serde(default)]
    pub qd: Option<Vec<String>>,
    /// Joint accelerations, for `derivatives = "logged"`. Default `qdd1..qddn`.
    #[serde(default)]
    pub qdd: Option<Vec<String>>,
    /// Measured torques, or drive commands when gains are given. Default `tau1..taun`.
    #[serde(default)]
    pub tau: Option<Vec<String>>,
}

#[derive(Debug, Clone, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    /// Per joint: torque = gain * column. Default 1 (the column already holds torques).
    #[serde(default)]
    pub tau: Option<Vec<Gain>>,
}

/// Where velocities and accelerations come from.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Derivatives {
    /// Low-pass the positions zero-phase, then central differences (the "band-pass filter").
    Filtered,
    /// Use logged velocity and acceleration columns as they are.
    Logged,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Processing {
    /// Default `filtered`.
    #[serde(default = "d_derivatives")]
    pub derivatives: Derivatives,
    /// Butterworth order of the position low-pass. Default 4.
    #[serde(default = "d_order")]
    pub lowpass_order: usize,
    /// Cut-off of the position low-pass in Hz. Default: a tenth of the sampling rate
    /// (100 Hz at 1 kHz, as in the EMPS benchmark).
    #[serde(default)]
    pub lowpass_cutoff: Option<f64>,
    /// Samples dropped at the start after differentiation. Default 49 (MATLAB benchmark:
    /// rows 50..N are kept).
    #[serde(default = "d_drop_start")]
    pub drop_start: usize,
    /// Samples dropped at the end. Default 0.
    #[serde(default)]
    pub drop_end: usize,
    /// Parallel decimation factor applied to Y and every column of W. Default 10; 1 = none.
    #[serde(default = "d_decimate")]
    pub decimate: usize,
    /// filtfilt edge padding: `matlab` (3 (nfilt - 1), default) or `scipy` (3 nfilt).
    #[serde(default = "d_padding")]
    pub padding: Padding,
    /// Samples kept by decimate: `matlab` (default) or `scipy`.
    #[serde(default = "d_offset")]
    pub decimate_offset: DecimateOffset,
    /// Sampling period in s. Default: (t_last - t_first) / (N - 1).
    #[serde(default)]
    pub dt: Option<f64>,
    /// Velocity dead band: rows of a joint whose decimated estimated velocity is below this
    /// (joint units per s) are left out. Default none (every row is used).
    #[serde(default)]
    pub min_velocity: Option<f64>,
    /// The logged torque is a zero-order-hold command held over `[t_k, t_k + T]` (a digital
    /// controller's log): the positions are moved to the hold midpoints `t_k + T/2` before
    /// differentiation. Without it, sampling the state at `t_k` biases M by about `Fv T / 2`.
    /// Default false.
    #[serde(default)]
    pub hold_midpoint: bool,
}

/// A velocity dead band must be a finite speed >= 0 (`key` names the setting).
pub(crate) fn check_min_velocity(key: &str, v: Option<f64>) -> Result<()> {
    match v {
        Some(v) if !(v >= 0.0 && v.is_finite()) => Err(Error::setting(key, format!("{v}: expected a finite speed >= 0"))),
        _ => Ok(()),
    }
}

fn d_derivatives() -> Derivatives {
    Derivatives::Filtered
}
fn d_order() -> usize {
    4
}
fn d_drop_start() -> usize {
    49
}
fn d_decimate() -> usize {
    10
}
fn d_padding() -> Padding {
    Padding::Matlab
}
fn d_offset() -> DecimateOffset {
    DecimateOffset::Matlab
}

impl Default for Processing {
    fn default() -> Self {
        toml::from_str("").expect("defaults parse")
    }
}

/// Friction model of every joint.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum FrictionModel {
    /// `Fv qd + Fc sign(qd)` (plus `OFF` when `offset = true`).
    Symmetric,
    /// `Fv+ qd O+ + Fc+ O+ + Fv- qd O- - Fc- O-`, `O± = (1 ± sign(qd)) / 2`.
    Asymmetric,
    /// No friction parameters.
    None,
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

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Estimation {
    /// Default `symmetric`.
    #[serde(default = "d_friction")]
    pub friction: FrictionModel,
    /// Identify an offset per joint. Default true.
    #[serde(default = "d_true")]
    pub offset: bool,
    /// Default `matlab-std`, as the EMPS benchmark; `unbiased` is eq. 8.
    #[serde(default = "d_sigma")]
    pub sigma: SigmaEstimate,
    /// Default `ols`; `wls` for several joints.
    #[serde(default = "d_weighting")]
    pub weighting: Weighting,
    /// A base parameter is "not excited" by the data when its unit-norm column of W keeps
    /// less than this fraction outside the span of the others. Default 1e-6.
    #[serde(default = "d_rank_tol")]
    pub rank_tol: f64,
}

fn d_friction() -> FrictionModel {
    FrictionModel::Symmetric
}
fn d_true() -> bool {
    true
}
fn d_sigma() -> SigmaEstimate {
    SigmaEstimate::MatlabStd
}
fn d_weighting() -> Weighting {
    Weighting::Ols
}
fn d_rank_tol() -> f64 {
    1e-6
}

impl Default for Estimation {
    fn default() -> Self {
        toml::from_str("").expect("defaults parse")
    }
}

/// The whole identification config. Relative paths are relative to the config file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentifyConfig {
    /// Model file (TOML) or built-in example name.
    pub model: PathBuf,
    /// Estimation data (CSV or MAT).
    pub data: Option<PathBuf>,
    /// Optional cross-validation data, processed the same way.
    #[serde(default)]
    pub validate: Option<PathBuf>,
    #[serde(default)]
    pub columns: Columns,
    #[serde(default)]
    pub gains: Gains,
    #[serde(default)]
    pub processing: Processing,
    #[serde(default)]
    pub estimation: Estimation,
}

impl IdentifyConfig {
    pub fn load(path: impl AsRef<Path>) -> Result<IdentifyConfig> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let mut cfg: IdentifyConfig = toml::from_str(&text).map_err(|e| Error::File {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let resolve = |p: &PathBuf| if p.is_relative() { dir.join(p) } else { p.clone() };
        let model = resolve(&cfg.model);
        // Keep a built-in example name as it is when no such file exists.
        if model.exists() || cfg.model.components().count() > 1 {
            cfg.model = model;
        }
        cfg.data = cfg.data.as_ref().map(resolve);
        cfg.validate = cfg.validate.as_ref().map(resolve);
        cfg.check()?;
        Ok(cfg)
    }

    pub fn check(&self) -> Result<()> {
        let p = &self.processing;
        if p.lowpass_order == 0 || p.lowpass_order > 12 {
            return Err(Error::setting("processing.lowpass_order", "expected 1..=12"));
        }
        if let Some(fc) = p.lowpass_cutoff {
            if !(fc > 0.0 && fc.is_finite()) {
                return Err(Error::setting("processing.lowpass_cutoff", "must be a positive frequency in Hz"));
            }
        }
        if p.decimate == 0 {
            return Err(Error::setting("processing.decimate", "must be at least 1"));
        }
        if let Some(dt) = p.dt {
            if !(dt > 0.0 && dt.is_finite()) {
                return Err(Error::setting("processing.dt", "must be positive"));
            }
        }
        if !(self.estimation.rank_tol > 0.0 && self.estimation.rank_tol < 1.0) {
            return Err(Error::setting("estimation.rank_tol", "must be in (0, 1)"));
        }
        Ok(())
    }
}
