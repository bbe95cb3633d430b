//! What an identification hands back: the estimate with its standard deviations and fit
//! ([`Identification`]), and a whole run from a config ([`IdentifyRun`]).

use super::config::Weighting;
use super::delay::DelayScan;
use super::experiment::Experiment;
use super::fit::Fit;
use super::ls::LsSolution;
use super::{refine, select, Observation};
use crate::consistency::{ConsistencyMode, ConsistentSolution};
use crate::model::Model;
use crate::parameters::ParameterModel;

/// Result of IDIM-LS on one data set.
#[derive(Debug, Clone)]
pub struct Identification {
    pub names: Vec<String>,
    pub solution: LsSolution,
    pub fit: Fit,
    pub observation: Observation,
    /// Estimated `W chi` on the decimated rows (for plots).
    pub estimate: Vec<f64>,
    pub weighting: Weighting,
    /// The `%sigma` above which a parameter is warned about (`estimation.std_pct_bound`).
    pub std_pct_bound: f64,
    /// The torque delay used and, when estimated, the scan.
    pub delay: Option<DelayScan>,
    /// What may bias the result: per experiment, then the estimate's.
    pub warnings: Vec<String>,
    /// The physically consistent estimate (`[estimation] consistency = "lmi"`): then `fit` and
    /// `estimate` are its own, and `unconstrained_fit` the least squares'.
    pub consistent: Option<ConsistentSolution>,
    pub unconstrained_fit: Option<Fit>,
    /// How the derived cut-off and decimation were chosen among candidates (none when the
    /// config gives them, or `processing.select = false`).
    pub selection: Option<select::Selection>,
    /// IDIM-IV or DIDIM (`[estimation] method`): then `solution` holds its values and
    /// standard deviations, and this the iterations, from the IDIM-LS start.
    pub refined: Option<refine::Refined>,
}

impl Identification {
    /// The estimate a user takes away: the consistent one when asked for, else the LS values.
    pub fn values(&self) -> &[f64] {
        self.consistent.as_ref().map_or(&self.solution.values, |c| &c.values)
    }

    /// The standard deviations of [`values`](Self::values): IDIM-LS's (paper eq. 9), or the
    /// consistent estimate's local covariance scaled by the same `sigma_rho`.
    pub fn std(&self) -> Vec<f64> {
        match &self.consistent {
            Some(c) => c.std_per_sigma.iter().zip(&self.solution.excited).map(|(s, e)| if *e { self.solution.sigma_rho * s } else { 0.0 }).collect(),
            None => self.solution.std.clone(),
        }
    }

    /// The method that produced `solution`, as the console and the report name it: IDIM-IV,
    /// DIDIM, IDIM-WLS or IDIM-LS.
    pub fn method_name(&self) -> &'static str {
        match self.refined.as_ref().map(|r| r.method) {
            Some(refine::Method::Iv) => "IDIM-IV",
            Some(refine::Method::Didim) => "DIDIM",
            _ if self.weighting == Weighting::Wls => "IDIM-WLS",
            _ => "IDIM-LS",
        }
    }

    /// Which set [`values`](Self::values) holds: `"lmi"` (the physically consistent one) or
    /// `"ls"` (IDIM-LS, weighted or not).
    /// With IDIM-IV or DIDIM: `"iv"`, `"didim"`, `"iv-lmi"`, `"didim-lmi"`.
    pub fn estimate_name(&self) -> String {
        match (&self.refined, &self.consistent) {
            (Some(r), c) => refine::estimate_name(r.method, if c.is_some() { ConsistencyMode::Lmi } else { ConsistencyMode::None }),
            (None, Some(_)) => "lmi".into(),
            (None, None) => "ls".into(),
        }
    }
}


/// A whole IDIM-LS run from a config: the model, its parameterisation, the identification on
/// the estimation experiments and the cross-validation.
#[derive(Debug, Clone)]
pub struct IdentifyRun {
    pub model: Model,
    pub parameters: ParameterModel,
    pub experiments: Vec<Experiment>,
    pub identification: Identification,
    pub validation: Option<Fit>,
}
