//! Scenario files (TOML): plant, trajectory, controller, sensors, events, duration, seed.

use super::{PlantFriction, Sensors};
use crate::control::EdotMode;
use crate::error::{Error, Result};
use crate::control::{Cascade, Controller, Ctc, Pd};
use crate::io::{MatFile, Table};
use crate::model::{params::idx, Model, ModelSource, N_STD};
use crate::parameters::{FrictionModel, ParameterModel};
use crate::trajectory::{Fourier, HoldAfter, Move, Sampled, Trajectory, Trapezoidal};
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
    /// A rest-to-rest Fourier series as `idim excite` writes it:
    /// `q_j = q0_j + sum_k a_jk sin(k wf t) / (k wf) + b_jk (1 - cos(k wf t)) / (k wf)`.
    Series { period: f64, q0: Vec<f64>, a: Vec<Vec<f64>>, b: Vec<Vec<f64>> },
    /// The `[trajectory]` table of another TOML file (the output of `idim excite -o X.toml`).
    File { file: PathBuf },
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
    /// A joint PD without feed-forward, `tau = sat(gain (kp e + kd (qd_r - qd_m)))` with
    /// `qd_m` the backward difference of the measured position (BIRDy's benchmark). Each key
    /// one value per joint or one for all; `gain` default 1, `saturation` (N m) default none.
    Pd {
        kp: Vec<f64>,
        kd: Vec<f64>,
        #[serde(default)]
        gain: Vec<f64>,
        #[serde(default)]
        saturation: Vec<f64>,
    },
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

impl Event {
    /// Attach the payload to its link of `model`.
    pub fn apply(&self, model: &mut Model) {
        let p = &mut model.params_mut(self.joint - 1).0;
        p[idx::M] += self.mass;
        for (k, c) in [idx::MX, idx::MY, idx::MZ].iter().enumerate() {
            p[*c] += self.first_moment[k];
        }
        for (k, c) in [idx::XX, idx::XY, idx::XZ, idx::YY, idx::YZ, idx::ZZ].iter().enumerate() {
            p[*c] += self.inertia[k];
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The true robot (model file or built-in example).
    pub plant: ModelSource,
    /// Simulated time [s]; default: one trajectory period or the table's length.
    #[serde(default)]
    pub duration: Option<f64>,
    /// Controller rate [Hz]. Default 1000.
    #[serde(default = "d_rate")]
    pub rate: f64,
    /// Rate of the log [Hz]: every `rate / log_rate`-th controller sample is recorded (an
    /// integer ratio). Default: the controller's rate.
    #[serde(default)]
    pub log_rate: Option<f64>,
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

/// The fastest controller accepted [Hz], and the most RK4 steps per period.
pub const MAX_RATE: f64 = 1e6;
pub const MAX_SUBSTEPS: usize = 10_000;

/// A file whose `[trajectory]` table is read.
#[derive(Deserialize)]
struct TrajectoryFile {
    trajectory: TrajectorySpec,
}

impl TrajectorySpec {
    /// The `[trajectory]` of `path` (a series, from `idim excite`; not another file).
    pub fn from_file(path: &Path) -> Result<TrajectorySpec> {
        let text = crate::io::bounded::read_text(path, crate::io::bounded::TEXT_LIMIT)?;
        let f: TrajectoryFile = toml::from_str(&text).map_err(|e| Error::File { path: path.into(), message: e.to_string() })?;
        match f.trajectory {
            t @ TrajectorySpec::Series { .. } => Ok(t),
            _ => Err(Error::File { path: path.into(), message: "[trajectory]: expected kind = \"series\" (the output of `idim excite`)".into() }),
        }
    }

    /// Settings a trajectory's constructor does not see.
    fn check(&self) -> Result<()> {
        match self {
            TrajectorySpec::Fourier { period, harmonics, fraction, .. } => {
                if !(*period > 0.0 && period.is_finite()) {
                    return Err(Error::setting("trajectory.period", format!("{period}: must be a positive duration")));
                }
                if !(1..=1000).contains(harmonics) {
                    return Err(Error::setting("trajectory.harmonics", format!("{harmonics}: expected 1..=1000")));
                }
                if !(*fraction > 0.0 && *fraction <= 1.0) {
                    return Err(Error::setting("trajectory.fraction", format!("{fraction}: expected a fraction of the limits in (0, 1]")));
                }
            }
            TrajectorySpec::Series { period, q0, a, b } => {
                if !(*period > 0.0 && period.is_finite()) {
                    return Err(Error::setting("trajectory.period", format!("{period}: must be a positive duration")));
                }
                let k = a.first().map_or(0, |r| r.len());
                let shape = a.len() == q0.len() && b.len() == q0.len() && a.iter().chain(b).all(|r| r.len() == k) && (1..=1000).contains(&k);
                if !shape {
                    return Err(Error::setting("trajectory", "q0, a and b must have one row per joint and 1..=1000 harmonics in every row"));
                }
                if q0.iter().chain(a.iter().flatten()).chain(b.iter().flatten()).any(|v| !v.is_finite()) {
                    return Err(Error::setting("trajectory", "q0, a and b must be finite"));
                }
            }
            TrajectorySpec::Trapezoidal { start, cycle, .. } => {
                if !start.is_finite() || cycle.is_some_and(|c| !(c > 0.0 && c < 1e7)) {
                    return Err(Error::setting("trajectory", "start must be finite and cycle a positive duration"));
                }
            }
            _ => {}
        }
        Ok(())
    }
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

impl TrajectorySpec {
    /// The trajectory this table describes, for `plant` (a `fourier` series is fitted to its
    /// limits); a `file` must have been [`resolved`](Self::resolved).
    pub fn build(&self, plant: &Model) -> Result<Box<dyn Trajectory>> {
        Ok(match self {
            TrajectorySpec::Emps => Box::new(Trapezoidal::emps_cycle()),
            TrajectorySpec::Trapezoidal { start, moves, cycle } => Box::new(Trapezoidal::new(*start, moves, *cycle)?),
            TrajectorySpec::Fourier { period, harmonics, seed, fraction } => {
                Box::new(Fourier::exciting(plant, 2.0 * std::f64::consts::PI / period, *harmonics, *seed, *fraction)?)
            }
            TrajectorySpec::Series { period, q0, a, b } => {
                Box::new(Fourier::at_rest(2.0 * std::f64::consts::PI / period, q0, a.clone(), b.clone())?)
            }
            TrajectorySpec::File { file } => return Err(Error::setting("trajectory", format!("{}: not loaded", file.display()))),
            TrajectorySpec::Table { file, columns, t } => {
                let is_mat = file.extension().is_some_and(|e| e.eq_ignore_ascii_case("mat"));
                let table = if is_mat { MatFile::read(file)?.to_table() } else { Table::read_csv(file)? };
                let tv = table.column(t.as_deref().unwrap_or("t"))?;
                let dt = crate::identification::check_time(tv, &table.source)?;
                let q = columns.iter().map(|c| table.column(c).map(|v| v.to_vec())).collect::<Result<Vec<_>>>()?;
                Box::new(Sampled::new(tv[0], dt, q))
            }
        })
    }

    /// The table with its file relative to `dir`, and a `file` (another TOML's
    /// `[trajectory]`, as `idim excite -o X.toml` writes it) read in.
    pub fn resolved(mut self, dir: &Path) -> Result<TrajectorySpec> {
        if let TrajectorySpec::Table { file, .. } | TrajectorySpec::File { file } = &mut self {
            if file.is_relative() {
                *file = dir.join(&*file);
            }
        }
        match &self {
            TrajectorySpec::File { file } => TrajectorySpec::from_file(file),
            _ => Ok(self),
        }
    }
}

impl Scenario {
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario> {
        let path = path.as_ref();
        let text = crate::io::bounded::read_text(path, crate::io::bounded::TEXT_LIMIT)?;
        Self::parse(&text, path.parent().unwrap_or(Path::new("."))).map_err(|e| e.in_config(path))
    }

    /// A scenario from TOML text, relative paths relative to the working directory.
    pub fn from_toml_str(text: &str) -> Result<Scenario> {
        Self::parse(text, Path::new("."))
    }

    /// A scenario from TOML text whose relative paths are relative to `dir`.
    pub fn parse(text: &str, dir: &Path) -> Result<Scenario> {
        let mut s: Scenario = toml::from_str(text).map_err(|e| Error::File { path: "<scenario>".into(), message: e.to_string() })?;
        s.plant = s.plant.resolved(dir);
        s.trajectory = s.trajectory.clone().resolved(dir)?;
        s.check()?;
        Ok(s)
    }

    pub fn check(&self) -> Result<()> {
        if !(self.rate > 0.0 && self.rate <= MAX_RATE) {
            return Err(Error::setting("rate", format!("{}: expected a controller rate in (0, {MAX_RATE}] Hz", self.rate)));
        }
        self.log_every()?;
        if !(1..=MAX_SUBSTEPS).contains(&self.substeps) {
            return Err(Error::setting("substeps", format!("{}: expected 1..={MAX_SUBSTEPS} RK4 steps per period", self.substeps)));
        }
        if let Some(d) = self.duration {
            if !(d > 0.0 && d.is_finite()) {
                return Err(Error::setting("duration", "must be positive"));
            }
            self.check_work(d)?;
        }
        for (key, v) in [("hold_after", self.hold_after), ("limit_margin", Some(self.limit_margin))] {
            if let Some(v) = v {
                if !(v >= 0.0 && v.is_finite()) {
                    return Err(Error::setting(key, format!("{v}: must be finite and >= 0")));
                }
            }
        }
        if let Some(q) = &self.q0 {
            if q.iter().any(|v| !v.is_finite()) {
                return Err(Error::setting("q0", "NaN or infinite position"));
            }
        }
        for (i, e) in self.events.iter().enumerate() {
            let finite = e.mass.is_finite() && e.first_moment.iter().chain(&e.inertia).all(|v| v.is_finite());
            if e.joint == 0 || !(e.t >= 0.0 && e.t.is_finite()) || !finite {
                return Err(Error::setting(format!("event[{i}]"), "needs a finite t >= 0, a joint from 1 and finite mass, first moment and inertia"));
            }
        }
        self.trajectory.check()?;
        if let Some(i) = &self.ilic {
            i.check(self.rate)?;
        }
        Ok(())
    }

    /// Controller samples per logged sample (`rate / log_rate`, an integer).
    pub fn log_every(&self) -> Result<usize> {
        let Some(l) = self.log_rate else { return Ok(1) };
        let k = self.rate / l;
        if !(l > 0.0 && l.is_finite()) || k < 1.0 - 1e-9 || (k - k.round()).abs() > 1e-9 * k {
            return Err(Error::setting("log_rate", format!("{l} Hz: expected the controller's rate ({} Hz) divided by a whole number", self.rate)));
        }
        Ok(k.round() as usize)
    }

    /// Refuse a run that cannot finish: more than 1e8 controller periods or 2e9 plant steps.
    pub fn check_work(&self, duration: f64) -> Result<()> {
        let periods = duration * self.rate;
        let steps = periods * self.substeps as f64;
        if periods < 1.0 {
            return Err(Error::setting("rate", format!("{} Hz over {duration} s: not one controller period runs", self.rate)));
        }
        if periods > 1e8 || steps > 2e9 {
            return Err(Error::setting(
                "duration",
                format!("{duration} s at {} Hz with {} sub-steps: {periods:.2e} periods and {steps:.2e} plant steps (hours of computation; the limits are 1e8 and 2e9)", self.rate, self.substeps),
            ));
        }
        Ok(())
    }

    /// The plant with every event up to time `t` applied.
    pub fn plant_at(&self, plant: &Model, t: f64) -> Model {
        let mut m = plant.clone();
        for e in self.events.iter().filter(|e| e.t <= t) {
            e.apply(&mut m);
        }
        m
    }
}

impl ControllerSpec {
    /// The controller of a plain simulation run: CTC on the plant's structure (symmetric
    /// friction and offsets) from its initial parameters, or the EMPS cascade controller.
    pub fn build(&self, plant: &Model, dt: f64) -> Result<Box<dyn Controller>> {
        Ok(match self {
            ControllerSpec::Ctc { omega, xi, alpha, edot, initial } => {
                let pm = ParameterModel::new(plant, FrictionModel::Symmetric, true)?;
                let chi0 = initial_parameters(&pm, plant, initial)?;
                Box::new(Ctc::new(plant, pm, chi0, *omega, *xi, *alpha, *edot, dt)?)
            }
            ControllerSpec::Cascade { kp, kv } => {
                if plant.dof() != 1 {
                    return Err(Error::setting("controller", "the cascade controller is for one joint"));
                }
                Box::new(Cascade::new(*kp, *kv, plant.joint(0).drive_gain.unwrap_or(1.0), dt))
            }
            ControllerSpec::Pd { .. } => Box::new(self.pd(plant.dof(), dt)?),
        })
    }

    /// The PD of a `kind = "pd"` table for `n` joints at period `dt`.
    pub fn pd(&self, n: usize, dt: f64) -> Result<Pd> {
        let ControllerSpec::Pd { kp, kd, gain, saturation } = self else {
            return Err(Error::setting("controller.kind", "expected \"pd\""));
        };
        let joint = |v: &[f64], default: f64, key: &str| {
            super::sensors::per_joint(v, n, default, key).map_err(|_| Error::setting(format!("controller.{key}"), format!("{} values for {n} joints", v.len())))
        };
        if kp.is_empty() || kd.is_empty() {
            return Err(Error::setting("controller", "a PD needs kp and kd"));
        }
        Pd::new(&joint(kp, 0.0, "kp")?, &joint(kd, 0.0, "kd")?, &joint(gain, 1.0, "gain")?, &joint(saturation, f64::INFINITY, "saturation")?, dt)
    }
}

/// The controller's initial parameters (eq. 28 by default: zero except the rotor inertias).
pub fn initial_parameters(pm: &ParameterModel, plant: &Model, initial: &Option<Initial>) -> Result<Vec<f64>> {
    match initial {
        Some(Initial::Named(s)) if s == "true" => Ok(pm.values_of(plant)),
        Some(Initial::Named(s)) => Err(Error::setting("controller.initial", format!("`{s}`: expected \"true\" or a table of base values"))),
        Some(Initial::Values(map)) => {
            let mut v = vec![0.0; pm.len()];
            for (name, value) in map {
                let i = pm.names.iter().position(|n| n == name).ok_or_else(|| {
                    Error::setting("controller.initial", format!("unknown parameter `{name}` (parameters: {})", pm.names.join(", ")))
                })?;
                v[i] = *value;
            }
            Ok(v)
        }
        None => {
            let mut chi = vec![0.0; plant.n_std()];
            for j in 0..plant.dof() {
                chi[j * N_STD + idx::IA] = plant.joint(j).params.0[idx::IA];
            }
            Ok(pm.values_of(&plant.with_standard_parameters(&chi)?))
        }
    }
}

impl Scenario {
    /// The reference trajectory for `plant` (held from `hold_after` on, if set).
    pub fn trajectory(&self, plant: &Model) -> Result<Box<dyn Trajectory>> {
        let traj = self.trajectory.build(plant)?;
        if traj.dof() != plant.dof() {
            return Err(Error::setting("trajectory", format!("{} joints, the plant has {}", traj.dof(), plant.dof())));
        }
        Ok(match self.hold_after {
            Some(t_stop) => Box::new(HoldAfter { inner: traj, t_stop }),
            None => traj,
        })
    }
}
