//! The parameter set the user chooses: the friction model, which drive terms each joint
//! has identified (`Ia`, `Fv`, `Fc`, `OFF`), and standard parameters known beforehand (a
//! payload, a motor inertia from a data sheet), which are not identified: their torque is
//! subtracted from `Y` and their columns removed.

use crate::error::{Error, Result};
use crate::model::{params::idx, Model, N_STD};
use serde::{Deserialize, Serialize};

/// Friction model of every joint.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum FrictionModel {
    /// `Fv qd + Fc sign(qd)` (plus `OFF` when an offset is identified).
    Symmetric,
    /// `Fv+ qd O+ + Fc+ O+ + Fv- qd O- - Fc- O-`, `O± = (1 ± sign(qd)) / 2`.
    Asymmetric,
    /// No friction parameters.
    None,
}

/// The drive terms identified for a joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct DriveTerms {
    #[serde(rename = "Ia")]
    pub ia: bool,
    #[serde(rename = "Fv")]
    pub fv: bool,
    #[serde(rename = "Fc")]
    pub fc: bool,
    #[serde(rename = "OFF")]
    pub off: bool,
}

impl Default for DriveTerms {
    fn default() -> Self {
        DriveTerms { ia: true, fv: true, fc: true, off: true }
    }
}

/// One joint's departures from the drive terms of all joints (`[[estimation.joint]]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveOverride {
    /// 1-based joint number.
    pub joint: usize,
    #[serde(rename = "Ia", default)]
    pub ia: Option<bool>,
    #[serde(rename = "Fv", default)]
    pub fv: Option<bool>,
    #[serde(rename = "Fc", default)]
    pub fc: Option<bool>,
    #[serde(rename = "OFF", default)]
    pub off: Option<bool>,
}

/// What the parameter vector holds besides the rigid base parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterSpec {
    pub friction: FrictionModel,
    /// The drive terms of every joint, and per-joint departures from them.
    pub drive: DriveTerms,
    pub joints: Vec<DriveOverride>,
    /// Known standard parameters by name (`Ia3`, `M6`, `Iam6`) with their values.
    pub known: Vec<(String, f64)>,
}

impl ParameterSpec {
    /// Every joint with `Ia`, friction per `friction` and an offset when `offset`.
    pub fn new(friction: FrictionModel, offset: bool) -> ParameterSpec {
        let f = friction != FrictionModel::None;
        ParameterSpec { friction, drive: DriveTerms { ia: true, fv: f, fc: f, off: offset }, joints: Vec::new(), known: Vec::new() }
    }

    /// The drive terms of joint `j` (0-based).
    pub fn drive_of(&self, j: usize) -> DriveTerms {
        let mut d = self.drive;
        for o in self.joints.iter().filter(|o| o.joint == j + 1) {
            d.ia = o.ia.unwrap_or(d.ia);
            d.fv = o.fv.unwrap_or(d.fv);
            d.fc = o.fc.unwrap_or(d.fc);
            d.off = o.off.unwrap_or(d.off);
        }
        if self.friction == FrictionModel::None {
            d.fv = false;
            d.fc = false;
        }
        d
    }

    /// The known parameters as standard columns of `model`, checked.
    pub fn known_columns(&self, model: &Model) -> Result<Vec<(usize, f64)>> {
        for o in &self.joints {
            if o.joint == 0 || o.joint > model.dof() {
                return Err(Error::setting("estimation.joint", format!("joint {} out of range 1..={}", o.joint, model.dof())));
            }
        }
        let mut out = Vec::new();
        for (name, v) in &self.known {
            let c = model.standard_index(name).ok_or_else(|| {
                Error::setting(format!("known.{name}"), format!("no such standard parameter (names are XX1 .. OFF{}{})", model.dof(), if model.coupled_motors().is_empty() { "" } else { ", Iam/Fvm/Fcm of coupled motors" }))
            })?;
            if !v.is_finite() {
                return Err(Error::setting(format!("known.{name}"), format!("{v}: must be finite")));
            }
            let friction_col = c < N_STD * model.dof() && matches!(c % N_STD, idx::FV | idx::FC);
            if friction_col && self.friction == FrictionModel::Asymmetric {
                return Err(Error::setting(format!("known.{name}"), "a known friction term needs `friction = \"symmetric\"`"));
            }
            if out.iter().any(|(k, _)| *k == c) {
                return Err(Error::setting(format!("known.{name}"), "given twice"));
            }
            out.push((c, *v));
        }
        Ok(out)
    }
}
