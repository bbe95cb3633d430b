//! What an experiment is: the files it is read from, how its samples are timed, which columns
//! hold which signals, the drive gains and the side of the transmission it was logged on. The
//! config ([`super::config`]) describes experiments with these types and the reader
//! ([`super::log`]) reads them, neither through the other.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One experiment: the files it is read from and how its samples are timed.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// As shown in reports (`name` in the config, else the file name).
    pub name: String,
    /// The file holding the positions (and velocities, accelerations when logged).
    pub positions: PathBuf,
    /// The file holding the torques (may be the positions file).
    pub torques: PathBuf,
    /// Sampling rate [Hz] for files without a time column.
    pub rate: Option<f64>,
    /// Only the samples with `span[0] <= t <= span[1]` [s] (e.g. a held-back part of one log
    /// for validation).
    pub span: Option<[f64; 2]>,
}

impl Experiment {
    /// One file with every channel and a time column.
    pub fn file(path: impl Into<PathBuf>) -> Experiment {
        let path = path.into();
        Experiment { name: display_name(&path), positions: path.clone(), torques: path, rate: None, span: None }
    }
    /// As shown to a user: the file, or both files.
    pub fn display(&self) -> String {
        if self.positions == self.torques {
            self.positions.display().to_string()
        } else {
            format!("{} + {}", self.positions.display(), self.torques.display())
        }
    }
}

/// The file name of a path, for reports.
pub fn display_name(path: &Path) -> String {
    path.file_name().map_or_else(|| path.display().to_string(), |f| f.to_string_lossy().into_owned())
}

/// Which side of the transmission a log was recorded on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum DataSide {
    /// Joint positions and joint torques (the default).
    #[default]
    Joint,
    /// Motor positions and motor torques: `q = R^-1 q_m + offset`, `tau = R' tau_m`.
    Motor,
}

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
