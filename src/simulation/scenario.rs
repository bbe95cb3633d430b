//! Scenario files (TOML): plant, trajectory, controller, sensors, events, duration, seed.

use super::PlantFriction;
use crate::control::EdotMode;
use crate::error::{Error, Result};
use crate::trajectory::Move;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "lowercase")]
pub enum TrajectorySpec {
    /// The EMPS excitation cycle of the paper's study (6.2 s).
    Emps,
    /// Trapezoidal moves for a one-joint robot.
    Trapezoidal { start: f64, moves: Vec<Move>, cycle: Option<f64> },
    /// Fourier series fitted to the model's limits.
    Fourier {
        /// Period in s.
        period: f64,
        #[serde(default = "d_harmonics")]
        harmonics: usize,
        #[serde(default = "d_seed")]
        seed: u64,
        /// Fraction of each limit used. Default 0.5.
        #[serde(default = "d_fraction")]
        fraction: f64,
    },
    /// Samples from a log (CSV or MAT): `columns` per joint, time column `t`.
    Table { file: PathBuf, columns: Vec<String>, #[serde(default)] t: Option<String> },
}

fn d_harmonics() -> usize {
    5
}
fn d_seed() -> u64 {
    1
}
fn d_fraction() -> f64 {
    0.5
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "lowercase")]
pub enum ControllerSpec {
    /// Computed Torque Control on base parameters (eq. 11-16).
    Ctc {
        /// Closed-loop natural pulsation [rad/s]. Default 2 pi 20.
        #[serde(default = "d_omega")]
        omega: f64,
        /// Damping. Default sqrt(2)/2.
        #[serde(default = "d_xi")]
        xi: f64,
        /// Smooth Coulomb `alpha`. Default 1000.
        #[serde(default = "d_alpha")]
        alpha: f64,
        /// `backward` (eq. 25, default) or `error-difference`.
        #[serde(default = "d_edot")]
        edot: EdotMode,
        /// Initial `chi_hat`: `"true"` (the plant's values), or named base values (others 0),
        /// e.g. `{ M1R = 100.0 }`. Default: eq. 28, zero except the rotor inertias `Ia`.
        #[serde(default)]
        initial: Option<Initial>,
    },
    /// The EMPS cascade controller `v = kp kv (q_r - q) - kv qd_m`.
    Cascade { kp: f64, kv: f64 },
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Initial {
    Named(String),
    Values(BTreeMap<String, f64>),
}

fn d_omega() -> f64 {
    2.0 * std::f64::consts::PI * 20.0
}
fn d_xi() -> f64 {
    std::f64::consts::FRAC_1_SQRT_2
}
fn d_alpha() -> f64 {
    1000.0
}
fn d_edot() -> EdotMode {
    EdotMode::Backward
}

/// Sensors and drive, one value per joint (a single value applies to all).
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Sensors {
    /// Encoder resolution on the joint side (m or rad per count); 0 = none.
    #[serde(default)]
    pub position_step: Vec<f64>,
    /// Encoder counts per motor revolution (alternative to `position_step`, with
    /// `transmission`): step = 2 pi / (counts transmission) rad for a revolute joint,
    /// 1 / (counts transmission) m for a prismatic one (EMPS: 50000 counts, 400 rev/m).
    #[serde(default)]
    pub counts_per_revolution: Vec<f64>,
    /// Motor revolutions per joint unit: the gear ratio (revolute) or revolutions per metre
    /// (prismatic). Default 1.
    #[serde(default)]
    pub transmission: Vec<f64>,
    /// White position noise, 1 sigma.
    #[serde(default)]
    pub position_noise: Vec<f64>,
    /// White torque noise added to the applied torque, 1 sigma.
    #[serde(default)]
    pub torque_noise: Vec<f64>,
    /// Command saturation in drive units (e.g. 10 V); default none.
    #[serde(default)]
    pub saturation: Vec<f64>,
}

/// A payload attached to a link at time `t`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Event {
    pub t: f64,
    /// 1-based joint whose link carries the payload.
    pub joint: usize,
    pub mass: f64,
    /// First moments `(MX, MY, MZ)` added, in frame j. Default 0.
    #[serde(default)]
    pub first_moment: [f64; 3],
    /// Inertia `(XX, XY, XZ, YY, YZ, ZZ)` added at the origin of frame j. Default 0.
    #[serde(default)]
    pub inertia: [f64; 6],
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The true robot (model file or built-in example).
    pub plant: PathBuf,
    /// Simulated time [s]; default: one trajectory period or the table's length.
    #[serde(default)]
    pub duration: Option<f64>,
    /// Controller rate [Hz]. Default 1000.
    #[serde(default = "d_rate")]
    pub rate: f64,
    /// RK4 sub-steps per control period. Default 10 (0.1 ms at 1 kHz).
    #[serde(default = "d_substeps")]
    pub substeps: usize,
    /// Plant Coulomb friction: `{ kind = "sign" }` (sticking, default) or
    /// `{ kind = "smooth", alpha = 1000.0 }`.
    #[serde(default = "d_friction")]
    pub plant_friction: PlantFriction,
    #[serde(default)]
    pub seed: u64,
    pub trajectory: TrajectorySpec,
    /// Stop exciting at this time and hold the reference.
    #[serde(default)]
    pub hold_after: Option<f64>,
    pub controller: ControllerSpec,
    #[serde(default)]
    pub sensors: Sensors,
    #[serde(default, rename = "event")]
    pub events: Vec<Event>,
    /// Initial positions (default: the reference at t = 0).
    #[serde(default)]
    pub q0: Option<Vec<f64>>,
    /// IDIM-ILIC settings (used by `idim ilic`).
    #[serde(default)]
    pub ilic: Option<crate::ilic::IlicSettings>,
    /// Simulation aborts if a joint leaves its limits by more than this fraction of its range.
    #[serde(default = "d_limit_margin")]
    pub limit_margin: f64,
}

fn d_rate() -> f64 {
    1000.0
}
fn d_substeps() -> usize {
    10
}
fn d_friction() -> PlantFriction {
    PlantFriction::Sign
}
fn d_limit_margin() -> f64 {
    0.5
}

impl Scenario {
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let mut s: Scenario = toml::from_str(&text).map_err(|e| Error::File { path: path.to_path_buf(), message: e.to_string() })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let resolve = |p: &PathBuf| if p.is_relative() { dir.join(p) } else { p.clone() };
        if dir.join(&s.plant).exists() {
            s.plant = resolve(&s.plant);
        }
        if let TrajectorySpec::Table { file, .. } = &mut s.trajectory {
            *file = resolve(file);
        }
        s.check()?;
        Ok(s)
    }

    pub fn from_toml_str(text: &str) -> Result<Scenario> {
        let s: Scenario = toml::from_str(text).map_err(|e| Error::File { path: "<scenario>".into(), message: e.to_string() })?;
        s.check()?;
        Ok(s)
    }

    pub fn check(&self) -> Result<()> {
        if !(self.rate > 0.0 && self.rate.is_finite()) {
            return Err(Error::setting("rate", "must be a positive frequency"));
        }
        if let Some(d) = self.duration {
            if !(d > 0.0 && d.is_finite()) {
                return Err(Error::setting("duration", "must be positive"));
            }
        }
        for e in &self.events {
            if e.joint == 0 || !(e.t >= 0.0) || !e.mass.is_finite() {
                return Err(Error::setting("event", "needs t >= 0, a joint from 1 and a finite mass"));
            }
        }
        Ok(())
    }
}
