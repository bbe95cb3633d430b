//! IDIM-ILIC (paper section V, eq. 17-28): the robot runs under CTC with `chi_hat^k`; over a
//! moving window the parameters are re-identified by least squares from the applied torque
//! `tau(chi_hat^k)` and the base regressor of the noise-free reference (eq. 23-24), and only
//! the essential ones (`%sigma < sigma_max`, section V-E) are put back into the controller.

mod consistent;
mod control_law;
mod control_loop;
mod controller;
mod essential;
mod external;
mod guard;
mod handoff;
mod hold;
mod identifier;
mod run;
mod schedule;
mod sweep;
mod updater;
mod worker;

pub use consistent::ConsistentUpdate;
pub use controller::{IlicController, IlicOptions, WindowRecord};
pub use essential::{select_essential, Essential};
pub use external::{plant_loop_from_toml, PlantLoop};
pub use control_loop::IlicLoop;
pub use guard::{LeaveOut, TrustRegion};
pub use handoff::SwapCounts;
pub use hold::HoldAverager;
pub use identifier::{FrozenWindow, Identifier, WindowSolution, WindowSolver};
pub use run::{controller_for, run_ilic, run_ilic_on, CtcGains, IlicRun, WindowReport};
pub use schedule::WindowSchedule;
pub use sweep::{run_sweep, summarise, Sweep, SweepKey, SweepResult, SweepRow};
pub use updater::WindowUpdater;
pub use worker::UpdateThread;

use crate::consistency::ConsistencyMode;
use crate::identification::{Estimation, SigmaEstimate, Weighting};
use serde::{Deserialize, Serialize};

/// The two discrete-time formulations (see the README, and `NOTES.md` for the measurements).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Formulation {
    /// The literal reading: `e_dot = qd_r - (q_k - q_(k-1))/T` (eq. 25), regressor sampled at
    /// `t_k`, Coulomb column `(2/pi) atan(alpha qd_r)`.
    Paper,
    /// Discrete-time corrections: `e_dot = (e_k - e_(k-1))/T` (no T/2 velocity lag, hence no
    /// steady offset while accelerating and no frozen holding force at stops), regressor
    /// averaged over each zero-order hold (Simpson over `[t_k, t_k + T]`, removing the
    /// `Fv T / (2 M)` bias on M of sampling at `t_k`), and the Coulomb column matching the
    /// plant's friction (`sign` on a sticking plant).
    Improved,
}

/// Coulomb column of the identification regressor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CoulombColumn {
    Atan,
    Sign,
}

/// ILIC settings (the `[ilic]` table of a scenario). Every key has a default.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IlicSettings {
    /// Default `improved`.
    pub formulation: Formulation,
    /// Window length `T_obs` [s]. Default: the trajectory period.
    pub t_obs: Option<f64>,
    /// Update rate `f_i` [Hz]. Default `1 / T_obs` (windows do not overlap).
    pub update_rate: Option<f64>,
    /// Essential-parameter bound `%sigma_max`. Default 15 (paper: 10-30).
    pub sigma_max: f64,
    /// Low-pass cut-off applied zero-phase to Y and every column of W [Hz]. Default 5.
    pub lowpass: f64,
    /// One sample kept every `keep_every` s after the low-pass. Default 0.05 (20 Hz).
    pub keep_every: f64,
    /// Coulomb column; default `atan` for `paper`, and for `improved` the plant's form
    /// (`sign` on a sticking plant, `atan` on a smooth one).
    pub coulomb: Option<CoulombColumn>,
    /// Identify an offset per joint. Default false (the paper's chi = (M, Fv, Fc)).
    pub offset: bool,
    /// Zero a joint's samples in Y and W while its reference velocity is zero at the start of
    /// the hold (at rest or leaving rest; see `IlicController`).
    /// Default: true for `improved` with the `sign` column (a sticking plant), else false.
    pub rest_mask: Option<bool>,
    /// Velocity dead band of the IDIM-LS run on the same windows (`processing.min_velocity`).
    /// Default: a tenth of the largest reference speed of the run.
    pub ls_min_velocity: Option<f64>,
    /// `sigma_rho` of the window solve ([GJJ] eq. 8). Default `unbiased`.
    pub sigma: SigmaEstimate,
    /// Rank tolerance of the window solve: a parameter is not excited by a window when its
    /// unit-norm column keeps less than this outside the span of the others. Default 1e-6.
    pub rank_tol: f64,
    /// Trust region of an update: refused when its parameters predict the previous window's
    /// torque with a relative error above this (and above twice the current ones'). Default 0.5.
    pub trust: f64,
    /// `"lmi"`: every update physically consistent (see `ConsistentUpdate`). Default `"none"`.
    pub consistency: ConsistencyMode,
    /// Time from a window's end to the step its update acts from [s]. Default 0 (the next
    /// step); a controller that solves its windows on another thread needs a few milliseconds,
    /// and a simulation given the same delay reproduces it exactly.
    pub swap_delay: f64,
}

impl Default for IlicSettings {
    fn default() -> Self {
        IlicSettings {
            formulation: Formulation::Improved,
            t_obs: None,
            update_rate: None,
            sigma_max: 15.0,
            lowpass: 5.0,
            keep_every: 0.05,
            coulomb: None,
            offset: false,
            rest_mask: None,
            ls_min_velocity: None,
            sigma: SigmaEstimate::Unbiased,
            rank_tol: 1e-6,
            trust: 0.5,
            consistency: ConsistencyMode::None,
            swap_delay: 0.0,
        }
    }
}

impl IlicSettings {
    /// Check every setting at the controller rate `rate` [Hz] (`ilic.*` keys in the errors).
    pub fn check(&self, rate: f64) -> crate::Result<()> {
        use crate::Error;
        let positive = |key: &str, v: f64| if v > 0.0 && v.is_finite() { Ok(()) } else { Err(Error::setting(format!("ilic.{key}"), format!("{v}: must be positive and finite"))) };
        for (key, v) in [("sigma_max", Some(self.sigma_max)), ("lowpass", Some(self.lowpass)), ("keep_every", Some(self.keep_every)), ("t_obs", self.t_obs), ("update_rate", self.update_rate), ("trust", Some(self.trust))] {
            if let Some(v) = v {
                positive(key, v)?;
            }
        }
        if !(self.swap_delay >= 0.0 && self.swap_delay.is_finite()) {
            return Err(Error::setting("ilic.swap_delay", format!("{}: must be zero or positive, and finite", self.swap_delay)));
        }
        if let Some(t) = self.t_obs {
            // The window's samples are kept (their filter state and kept rows): bounded.
            if t * rate > 1e8 {
                return Err(Error::setting("ilic.t_obs", format!("{t} s at {rate} Hz is {:.1e} samples a window (at most 1e8)", t * rate)));
            }
            if t / self.keep_every > 1e6 {
                return Err(Error::setting("ilic.t_obs", format!("{t} s keeps {:.1e} rows a window every {} s (at most 1e6)", t / self.keep_every, self.keep_every)));
            }
        }
        if let Some(f) = self.update_rate {
            if f > rate {
                return Err(Error::setting("ilic.update_rate", format!("{f} Hz is faster than the controller ({rate} Hz)")));
            }
        }
        self.estimation().check("ilic")
    }

    /// The window solve's estimation options (always OLS).
    pub fn estimation(&self) -> Estimation {
        Estimation { sigma: self.sigma, weighting: Weighting::Ols, rank_tol: self.rank_tol, consistency: self.consistency, ..Estimation::default() }
    }
}
