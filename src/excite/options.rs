//! The settings of a design and their checks.

use super::{Cartesian, Criterion, Gradient};
use crate::error::{Error, Result};
use crate::model::Model;

/// Settings of a design (`idim excite`).
#[derive(Debug, Clone)]
pub struct ExciteOptions {
    /// Period `T` [s]. Default 10.
    pub period: f64,
    /// Harmonics `K` per joint. Default 5.
    pub harmonics: usize,
    pub criterion: Criterion,
    /// Samples per second of the criterion (the figures) and of the optimiser's last stage.
    /// Default 10: 20 samples per period of the fifth harmonic of a 10 s series; the TX40
    /// figures at 10, 25 and 100 Hz agree within 1 % (NOTES.md). Above the coarse rate
    /// ([`coarse_rate`]) the starts run at the coarse rate and only the best is refined at this one.
    pub rate: f64,
    /// Samples per second of the final limit check (at least 1000 and 10 x `rate`).
    pub check_rate: f64,
    /// Rest position; default the middle of every joint's position range.
    pub q0: Option<Vec<f64>>,
    pub seed: u64,
    /// Random series drawn (the baseline, and the pool the starts come from). Default 20.
    pub random: usize,
    /// Optimiser starts (the best random series). Default 5.
    pub starts: usize,
    /// Respect the model's torque limits (`tau_max`, URDF `effort`) through the IDM.
    pub torque_limits: bool,
    pub cartesian: Cartesian,
    /// Fraction of every limit the design may use (position range about its middle,
    /// velocity, acceleration, torque): the margin a controller's tracking error needs.
    /// Default 1.
    pub range_fraction: f64,
    /// Fraction of every limit kept free in the optimiser (the dense check scales the rest
    /// away). Default 0.003.
    pub margin: f64,
    /// Torque noise [N m] of the predicted `%sigma`. Default 0.5.
    pub noise: f64,
    /// The optimiser's stop: outer (multiplier) and inner (L-BFGS) iterations per stage.
    /// Counts, not time, so that a seed gives the same design on any machine under any load.
    pub outer_iterations: usize,
    pub inner_iterations: usize,
    /// Criterion evaluations (distinct points) of one start over all its stages: what bounds
    /// a start's time, since a line search may take several evaluations per iteration.
    pub evaluations: usize,
    /// A safety time limit of the whole design [s], reported when it ends a start (it makes
    /// the design depend on the machine). Default none.
    pub max_seconds: Option<f64>,
    /// Threads the starts run on (0: one per core). The design does not depend on it.
    pub threads: usize,
    pub gradient: Gradient,
}

impl Default for ExciteOptions {
    fn default() -> Self {
        ExciteOptions {
            period: 10.0,
            harmonics: 5,
            criterion: Criterion::Cond,
            rate: 10.0,
            check_rate: 1000.0,
            q0: None,
            seed: 1,
            random: 20,
            starts: 5,
            torque_limits: false,
            cartesian: Cartesian::default(),
            range_fraction: 1.0,
            margin: 0.003,
            noise: 0.5,
            outer_iterations: OUTER_ITERATIONS,
            inner_iterations: INNER_ITERATIONS,
            evaluations: EVALUATIONS,
            max_seconds: None,
            threads: 0,
            gradient: Gradient::default(),
        }
    }
}

/// The default iteration caps of one optimiser stage (NOTES.md, "Exciting trajectories").
pub const OUTER_ITERATIONS: usize = 40;
pub const INNER_ITERATIONS: usize = 300;
/// Criterion evaluations per start: on the TX40 (5 harmonics, 10 s) 2000 reached cond 4.11
/// in 2.5 s, 4000 3.89 in 3.5 s, 5000 3.89 in 4.0 s (the 25 s design of before: 3.93).
pub const EVALUATIONS: usize = 4000;
/// Samples per period of the starts. 20 per period of the highest harmonic did as well for 5
/// harmonics (the same 10 Hz) but worse for 20 (TX40 at `--rate 40`, seeds 1 and 3: 0.33 and
/// 0.48 of the best random series' cond, against 0.26 and 0.32 from 100 samples, in 2-3 s
/// either way): the coarse criterion is a smoother landscape, and the refinement at the
/// criterion's rate corrects it.
pub const COARSE_SAMPLES: f64 = 100.0;

/// The rate the starts run at: [`COARSE_SAMPLES`] per period (10 Hz over 10 s), or the
/// criterion's rate when it is lower.
pub fn coarse_rate(o: &ExciteOptions) -> f64 {
    (COARSE_SAMPLES / o.period).min(o.rate)
}

/// The rest position (checked), after checking every setting.
pub(super) fn check_options(model: &Model, o: &ExciteOptions) -> Result<Vec<f64>> {
    check_settings(o)?;
    let middles = model.joints().iter().map(check_limits).collect::<Result<Vec<f64>>>()?;
    match &o.q0 {
        None => Ok(middles),
        Some(given) => check_q0(model, given),
    }
}

/// The settings that do not depend on the model.
fn check_settings(o: &ExciteOptions) -> Result<()> {
    if !(o.rate > 0.0 && o.rate <= 10_000.0) {
        return Err(Error::setting("rate", format!("{}: expected a sampling rate in (0, 10000] Hz", o.rate)));
    }
    let samples = o.period * o.rate;
    if !(o.period > 0.0 && o.period.is_finite()) {
        return Err(Error::setting("period", format!("{}: must be a positive duration in s", o.period)));
    }
    if !(1.0..=200_000.0).contains(&samples) {
        return Err(Error::setting("rate", format!("{samples:.0} samples per period: expected 1..=200000")));
    }
    for (key, v, lo, hi) in [("margin", o.margin, 0.0, 0.5), ("noise", o.noise, 0.0, f64::INFINITY), ("max-seconds", o.max_seconds.unwrap_or(1.0), 0.0, 1e6)] {
        if !(v >= lo && v < hi) || (key != "margin" && v <= 0.0) {
            let range = if key == "margin" { format!("[{lo}, {hi})") } else { format!("(0, {hi})") };
            return Err(Error::setting(key, format!("{v}: expected a number in {range}")));
        }
    }
    if !(1..=10_000_000).contains(&o.evaluations) {
        return Err(Error::setting("evaluations", format!("{}: expected 1..=10000000 criterion evaluations per start", o.evaluations)));
    }
    if !(1..=100_000).contains(&o.outer_iterations) || !(1..=100_000).contains(&o.inner_iterations) {
        return Err(Error::setting("iterations", format!("{} outer and {} inner iterations: expected 1..=100000 each", o.outer_iterations, o.inner_iterations)));
    }
    if !(1..=1000).contains(&o.random) || !(1..=o.random).contains(&o.starts) {
        return Err(Error::setting("starts", format!("{} starts from {} random series: expected 1 <= starts <= random <= 1000", o.starts, o.random)));
    }
    Ok(())
}

/// A joint's limits that some motion respects and that bound its amplitude; the middle of its
/// position range (0 without one), the default rest position.
fn check_limits(joint: &crate::model::Joint) -> Result<f64> {
    let l = joint.limits;
    let name = &joint.name;
    for (what, v) in [("velocity", l.qd_max), ("acceleration", l.qdd_max), ("torque", l.tau_max)] {
        if !(v > 0.0) {
            return Err(Error::setting(
                format!("joint {name} limits"),
                format!("{what} limit {v}: no motion respects it (a limit must be positive)"),
            ));
        }
    }
    if !(l.q_max > l.q_min) {
        return Err(Error::setting(format!("joint {name} limits"), format!("position range [{}, {}] is empty", l.q_min, l.q_max)));
    }
    let finite = [l.q_max - l.q_min, l.qd_max, l.qdd_max].iter().any(|v| v.is_finite());
    if !finite {
        return Err(Error::setting(
            format!("joint {name} limits"),
            "no position, velocity or acceleration limit: an exciting trajectory needs one to set its amplitude",
        ));
    }
    Ok(if l.q_min.is_finite() && l.q_max.is_finite() { 0.5 * (l.q_min + l.q_max) } else { 0.0 })
}

/// A given rest position: one value per joint, strictly inside each position range.
fn check_q0(model: &Model, given: &[f64]) -> Result<Vec<f64>> {
    let n = model.dof();
    if given.len() != n {
        return Err(Error::setting("q0", format!("{} values for a {n}-joint model", given.len())));
    }
    for (j, (v, joint)) in given.iter().zip(model.joints()).enumerate() {
        let l = joint.limits;
        if !(v.is_finite() && *v > l.q_min && *v < l.q_max) {
            return Err(Error::setting(
                "q0",
                format!("q0[{}] = {v} is outside joint {}'s position limits [{}, {}]", j + 1, joint.name, l.q_min, l.q_max),
            ));
        }
    }
    Ok(given.to_vec())
}

