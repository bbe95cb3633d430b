//! IDIM-ILIC for a plant idim does not simulate (a robot, MuJoCo): the controller built from
//! the controller's model, a reference trajectory and the loop's settings, without a
//! scenario. Its `chi_hat^0` is the model's own parameters (the prior): a parameter no window
//! updates stays at the model file's value, never at zero.

use super::run::{assemble, CtcGains};
use super::{CoulombColumn, IlicController, IlicSettings};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::parameters::{FrictionModel, ParameterModel};
use crate::simulation::scenario::TrajectorySpec;
use crate::trajectory::Trajectory;
use serde::Deserialize;

/// The loop an external plant runs: its rate, the CTC's gains, the drive's torque limits, and
/// the ILIC settings (a scenario's `[ilic]` table).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantLoop {
    /// Control rate [Hz].
    pub rate: f64,
    /// The CTC's natural frequency [rad/s] and damping (default 1).
    pub omega: f64,
    #[serde(default = "d_xi")]
    pub xi: f64,
    /// `alpha` of the `atan` friction compensation. Default 1000.
    #[serde(default = "d_alpha")]
    pub alpha: f64,
    /// Per joint [N m]: commands beyond are clipped by the drive, and their samples left out.
    #[serde(default)]
    pub torque_limit: Vec<f64>,
    #[serde(default)]
    pub ilic: IlicSettings,
}

fn d_xi() -> f64 {
    1.0
}
fn d_alpha() -> f64 {
    1000.0
}

impl IlicController {
    /// IDIM-ILIC on `model` (the controller's model: its structure, and its parameters as
    /// `chi_hat^0`) following `reference`, run by an external loop as `setup` says. The
    /// Coulomb column defaults to `sign` (a real joint, and MuJoCo's frictionloss, hold still
    /// below the friction force).
    pub fn for_plant(model: &Model, reference: Box<dyn Trajectory>, setup: &PlantLoop) -> Result<IlicController> {
        let n = model.dof();
        if reference.dof() != n {
            return Err(Error::setting("reference", format!("{} joints, the model has {n}", reference.dof())));
        }
        if !(setup.rate > 0.0 && setup.rate.is_finite()) {
            return Err(Error::setting("rate", format!("{}: must be a positive rate in Hz", setup.rate)));
        }
        for (key, v) in [("omega", setup.omega), ("xi", setup.xi), ("alpha", setup.alpha)] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(Error::setting(key, format!("{v}: must be positive and finite")));
            }
        }
        let limit = match setup.torque_limit.len() {
            0 => Vec::new(),
            k if k == n && setup.torque_limit.iter().all(|v| *v > 0.0) => setup.torque_limit.clone(),
            k => return Err(Error::setting("torque_limit", format!("{k} values: expected one positive limit per joint ({n})"))),
        };
        let set = &setup.ilic;
        let pm = ParameterModel::new(model, FrictionModel::Symmetric, set.offset)?;
        let chi0 = pm.values_of(model);
        let gains = CtcGains { omega: setup.omega, xi: setup.xi, alpha: setup.alpha };
        assemble(model, reference, 1.0 / setup.rate, &gains, set, set.formulation, set.coulomb.unwrap_or(CoulombColumn::Sign), (pm, chi0), limit)
    }
}

/// A plant loop and its reference from TOML text: the [`PlantLoop`] keys (`rate`, `omega`,
/// `xi`, `alpha`, `torque_limit`, `[ilic]`) and a `[trajectory]` table as a scenario's
/// (`kind = "file"` for a design of `idim excite`, `"table"` for samples of a log), its
/// files relative to `dir`.
pub fn plant_loop_from_toml(text: &str, dir: &std::path::Path) -> Result<(PlantLoop, TrajectorySpec)> {
    let mut table: toml::Table = toml::from_str(text).map_err(|e| Error::File { path: "<ilic setup>".into(), message: e.to_string() })?;
    let trajectory = table.remove("trajectory").ok_or_else(|| Error::setting("trajectory", "the reference is needed: a [trajectory] table"))?;
    let spec: TrajectorySpec = trajectory.try_into().map_err(|e: toml::de::Error| Error::setting("trajectory", e.to_string()))?;
    let setup: PlantLoop = toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| Error::File { path: "<ilic setup>".into(), message: e.to_string() })?;
    Ok((setup, spec.resolved(dir)?))
}
