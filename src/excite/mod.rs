//! Optimal exciting trajectories (paper section III: IDIM-LS and IDIM-ILIC need a trajectory
//! that excites every base parameter). A rest-to-rest Fourier series per joint
//! ([`series`]) is chosen to minimise the condition number of the column-equilibrated base
//! regressor or to maximise `ln det` of the information matrix ([`criterion`]), subject to
//! the joint limits at every sample, optionally the torque limits through the IDM and
//! Cartesian bounds on the link origins ([`problem`]), by an augmented Lagrangian method
//! ([`solver`]) from the best of several random series.
//!
//! Inside the optimiser the Coulomb column `sign(qd)` is smoothed (`(2/pi) atan(alpha qd)`),
//! because `sign` has no gradient and stalls gradient methods at the zero crossings; every
//! figure reported uses `sign`. The limits hold on a dense check grid (1 kHz at least), not
//! only at the optimiser's samples: each joint's coefficients are scaled down by the factor
//! that grid asks for (`q0 + s (q - q0)` stays inside the limits for `s <= 1`).

pub mod criterion;
pub mod output;
pub mod problem;
pub mod series;
pub mod solver;
mod verdict;

pub use criterion::{Criterion, Information};
pub use problem::{Cartesian, Problem};
pub use series::RestSeries;

use crate::base::{BaseOptions, BaseParameters};
use crate::dynamics::{frame_poses, gravity_torque, Coulomb, Data};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::trajectory::Fourier;
use rand::{Rng, SeedableRng};
use std::time::{Duration, Instant};

/// Settings of a design (`idim excite`).
#[derive(Debug, Clone)]
pub struct ExciteOptions {
    /// Period `T` [s]. Default 10.
    pub period: f64,
    /// Harmonics `K` per joint. Default 5.
    pub harmonics: usize,
    pub criterion: Criterion,
    /// Samples per second of the criterion and of the optimiser's constraints. Default 10:
    /// 20 samples per period of the fifth harmonic of a 10 s series; the TX40 figures at 10,
    /// 25 and 100 Hz agree within 1 % (NOTES.md), and the gradient's cost is linear in it.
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
    /// Fraction of every limit kept free in the optimiser (the dense check scales the rest
    /// away). Default 0.003.
    pub margin: f64,
    /// Torque noise [N m] of the predicted `%sigma`. Default 0.5.
    pub noise: f64,
    /// Time budget of all the starts together [s]. Default 25.
    pub max_seconds: f64,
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
            margin: 0.003,
            noise: 0.5,
            max_seconds: 25.0,
        }
    }
}

/// The figures of one trajectory, all with `sign` friction, over the `rate` samples.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Figures {
    /// Condition number of the column-equilibrated base regressor.
    pub cond: f64,
    /// Condition number in SI units, unscaled.
    pub cond_unscaled: f64,
    /// `ln det W'W`.
    pub logdet: f64,
    /// Predicted `%sigma` of every base parameter (`None` where the value is 0).
    pub percent_sigma: Vec<Option<f64>>,
    /// Median of the defined `%sigma`.
    pub median_percent_sigma: f64,
}

/// One optimiser start.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Start {
    pub from_random: usize,
    pub start_cond: f64,
    pub cond: f64,
    pub logdet: f64,
    pub status: String,
    /// Whether the last stage's optimiser converged (not stopped by time or iterations).
    pub converged: bool,
    /// Its final fixed-point residual (converged below 1e-5) and the largest violation of a
    /// limit row (scaled units, before the final scaling onto the limits).
    pub fixed_point_residual: f64,
    pub constraint_violation: f64,
    pub outer_iterations: usize,
    pub inner_iterations: usize,
    pub seconds: f64,
}

/// A designed exciting trajectory and how it was found.
#[derive(Debug, Clone)]
pub struct Design {
    pub series: RestSeries,
    /// Free coefficients (see [`RestSeries`]).
    pub x: Vec<f64>,
    pub trajectory: Fourier,
    pub criterion: Criterion,
    pub figures: Figures,
    /// The best of the random series (by the criterion), and the median random cond.
    pub random_best: Figures,
    /// The best random series' free coefficients.
    pub random_best_x: Vec<f64>,
    pub random_median_cond: f64,
    /// Random series drawn.
    pub random: usize,
    pub starts: Vec<Start>,
    /// Criterion and gradient evaluations of the optimiser.
    pub evaluations: usize,
    pub gradients: usize,
    pub seconds: f64,
    /// Base parameter names and the model's base values.
    pub names: Vec<String>,
    pub base_values: Vec<f64>,
    /// Peak of each limit's use over the check grid, per joint: `[position, velocity,
    /// acceleration, torque]` as fractions of the limit (position: of the way from `q0` to
    /// the nearer end it heads for).
    pub limit_use: Vec<[f64; 4]>,
    pub check_rate: f64,
    pub rate: f64,
    /// Lowest link origin over the check grid (m), when Cartesian bounds were given.
    pub lowest_origin: Option<f64>,
    /// `cond` of the design and of the best random series over the check grid (how much the
    /// criterion's sampling rate matters).
    pub cond_dense: f64,
    pub random_best_cond_dense: f64,
    /// What the figures do not say: main parameters the design leaves unidentified at the
    /// stated noise, starts the budget ended, no clear gain over the random series.
    pub warnings: Vec<String>,
}

fn check_options(model: &Model, o: &ExciteOptions) -> Result<Vec<f64>> {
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
    for (key, v, lo, hi) in [("margin", o.margin, 0.0, 0.5), ("noise", o.noise, 0.0, f64::INFINITY), ("max-seconds", o.max_seconds, 0.0, 1e6)] {
        if !(v >= lo && v < hi) || (key != "margin" && v <= 0.0) {
            return Err(Error::setting(key, format!("{v}: out of range")));
        }
    }
    if !(1..=1000).contains(&o.random) || !(1..=o.random).contains(&o.starts) {
        return Err(Error::setting("starts", format!("{} starts from {} random series: expected 1 <= starts <= random <= 1000", o.starts, o.random)));
    }
    let n = model.dof();
    let mut q0 = Vec::with_capacity(n);
    for joint in model.joints() {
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
        let mid = if l.q_min.is_finite() && l.q_max.is_finite() { 0.5 * (l.q_min + l.q_max) } else { 0.0 };
        q0.push(mid);
    }
    if let Some(given) = &o.q0 {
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
        q0.clone_from(given);
    }
    Ok(q0)
}

const SAFETY: f64 = 1.0 - 1e-6;

/// The largest factor on joint `j`'s coefficients that keeps its position, velocity and
/// acceleration inside the limits on the check grid.
fn joint_scale(model: &Model, series: &RestSeries, x: &[f64], check: &series::Basis, j: usize) -> f64 {
    let m = series.per_joint();
    let xj = &x[j * m..(j + 1) * m];
    let l = model.joint(j).limits;
    let q0 = series.q0[j];
    let mut s = f64::INFINITY;
    // 1e-6 below the limits: the peaks between check samples and the rounding of another
    // evaluation of the same series (the trajectory written out) stay inside.
    let (q_max, q_min, qd_max, qdd_max) = (q0 + (l.q_max - q0) * SAFETY, q0 + (l.q_min - q0) * SAFETY, l.qd_max * SAFETY, l.qdd_max * SAFETY);
    for r in 0..check.t.len() {
        let dot = |b: &nalgebra::DMatrix<f64>| xj.iter().enumerate().map(|(k, c)| b[(r, k)] * c).sum::<f64>();
        let (e, v, a) = (dot(&check.q), dot(&check.v), dot(&check.a));
        if e > 0.0 {
            s = s.min((q_max - q0) / e);
        } else if e < 0.0 {
            s = s.min((q_min - q0) / e);
        }
        if v != 0.0 {
            s = s.min(qd_max / v.abs());
        }
        if a != 0.0 {
            s = s.min(qdd_max / a.abs());
        }
    }
    s
}

/// Whether the torque and Cartesian limits hold for `x` on the check grid.
fn nonlinear_limits_hold(problem: &Problem, o: &ExciteOptions, x: &[f64], check: &series::Basis) -> bool {
    let n = problem.model.dof();
    if o.torque_limits {
        let (_, tau) = problem.regressor(x, check, Coulomb::Sign);
        for (k, t) in tau.iter().enumerate() {
            if t.abs() > problem.model.joint(k % n).limits.tau_max {
                return false;
            }
        }
    }
    let rows = o.cartesian.rows();
    rows.is_empty() || problem.origins(x, check).iter().all(|p| rows.iter().all(|&(c, lo, hi)| p[c] >= lo && p[c] <= hi))
}

/// Scale `x` onto the limits: each joint by its own factor (`cap` at most; `INFINITY` lets a
/// random series grow to touch its limits), then all together by bisection until the torque
/// and Cartesian limits hold.
fn make_feasible(problem: &Problem, o: &ExciteOptions, x: &mut [f64], check: &series::Basis, cap: f64) {
    let m = problem.series.per_joint();
    for j in 0..problem.model.dof() {
        let s = joint_scale(problem.model, &problem.series, x, check, j).min(cap);
        if s.is_finite() {
            x[j * m..(j + 1) * m].iter_mut().for_each(|c| *c *= s);
        }
    }
    if (o.torque_limits || !o.cartesian.is_empty()) && !nonlinear_limits_hold(problem, o, x, check) {
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            let trial: Vec<f64> = x.iter().map(|c| c * mid).collect();
            if nonlinear_limits_hold(problem, o, &trial, check) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        x.iter_mut().for_each(|c| *c *= lo);
    }
}

fn figures(problem: &Problem, o: &ExciteOptions, x: &[f64], base_values: &[f64]) -> Figures {
    let (w, _) = problem.regressor(x, &problem.basis, Coulomb::Sign);
    let info = Information::of(&w);
    let cov = info.covariance();
    let percent_sigma: Vec<Option<f64>> = base_values
        .iter()
        .enumerate()
        .map(|(i, v)| match &cov {
            Some(c) if *v != 0.0 => Some(100.0 * o.noise * c[(i, i)].max(0.0).sqrt() / v.abs()),
            Some(_) => None,
            None => (*v != 0.0).then_some(f64::INFINITY),
        })
        .collect();
    let mut defined: Vec<f64> = percent_sigma.iter().flatten().copied().collect();
    defined.sort_by(f64::total_cmp);
    let median = if defined.is_empty() { f64::NAN } else { defined[defined.len() / 2] };
    Figures { cond: info.cond(), cond_unscaled: info.cond_unscaled(), logdet: info.logdet(), percent_sigma, median_percent_sigma: median }
}

/// Whether `a` is better than `b` by the criterion.
fn better(c: Criterion, a: &Figures, b: &Figures) -> bool {
    match c {
        Criterion::Cond => a.cond < b.cond,
        Criterion::Logdet => a.logdet > b.logdet,
    }
}

/// The smoothing of `sign(qd)` inside the optimiser: `(2/pi) atan(alpha qd)` reaches 0.9 of
/// `sign` at 3 % of the smallest velocity limit.
fn smoothing(model: &Model) -> Coulomb {
    let vmin = model.joints().iter().map(|j| j.limits.qd_max).filter(|v| v.is_finite()).fold(f64::INFINITY, f64::min);
    let v = if vmin.is_finite() { vmin } else { 1.0 };
    Coulomb::Smooth { alpha: (0.9 * std::f64::consts::FRAC_PI_2).tan() / (0.03 * v) }
}

/// Design an exciting trajectory for `model`.
pub fn design(model: &Model, o: &ExciteOptions) -> Result<Design> {
    let started = Instant::now();
    let q0 = check_options(model, o)?;
    let n = model.dof();
    let series = RestSeries::new(o.period, q0.clone(), o.harmonics)?;
    let base = BaseParameters::compute(model, &BaseOptions::default())?;
    let base_values = base.base_values(&model.standard_parameters());
    let samples = (o.period * o.rate).round() as usize;
    if samples * n < base.rank() {
        return Err(Error::setting("rate", format!("{samples} samples x {n} joints cannot determine {} base parameters", base.rank())));
    }
    let problem = Problem::new(
        model,
        series.clone(),
        samples,
        o.criterion,
        base.independent.clone(),
        smoothing(model),
        o.torque_limits,
        &o.cartesian,
        o.margin,
    );
    let check_rate = o.check_rate.max(1000.0).max(10.0 * o.rate);
    let check = series.basis(((o.period * check_rate).round() as usize).max(samples));
    rest_is_feasible(model, o, &q0)?;
    let randoms = random_pool(&problem, o, &check, &base_values);
    let mut conds: Vec<f64> = randoms.iter().map(|r| r.2.cond).collect();
    conds.sort_by(f64::total_cmp);
    let random_median_cond = conds[conds.len() / 2];
    let random_best = randoms[0].2.clone();
    // Optimise from the best random series, inside the optimiser's margin.
    let mut best: Option<(Vec<f64>, Figures)> = None;
    let mut starts = Vec::new();
    let budget = Duration::from_secs_f64(o.max_seconds / o.starts as f64);
    for random in randoms.iter().take(o.starts) {
        let (x, f, start) = optimise_start(&problem, o, &check, &base_values, random, budget);
        starts.push(start);
        if best.as_ref().is_none_or(|(_, b)| better(o.criterion, &f, b)) {
            best = Some((x, f));
        }
    }
    let (mut x, mut fig) = best.expect("at least one start");
    // Never hand back something worse than the best random series.
    if better(o.criterion, &random_best, &fig) {
        x = randoms[0].1.clone();
        fig = random_best.clone();
    }
    let warnings = verdict::judge(model, o, series.wf, &base.names, &base_values, &fig, &random_best, &starts)?;
    let limit_use = limit_use(&problem, &x, &check);
    let lowest_origin = (!o.cartesian.is_empty()).then(|| problem.origins(&x, &check).iter().map(|p| p[2]).fold(f64::INFINITY, f64::min));
    let dense_cond = |x: &[f64]| Information::of(&problem.regressor(x, &check, Coulomb::Sign).0).cond();
    let (cond_dense, random_best_cond_dense) = (dense_cond(&x), dense_cond(&randoms[0].1));
    let (evaluations, gradients) = *problem.evaluations.borrow();
    Ok(Design {
        trajectory: series.trajectory(&x),
        series,
        x,
        criterion: o.criterion,
        figures: fig,
        random_best,
        random_median_cond,
        random_best_x: randoms[0].1.clone(),
        random: o.random,
        starts,
        evaluations,
        gradients,
        seconds: started.elapsed().as_secs_f64(),
        names: base.names.clone(),
        base_values,
        limit_use,
        check_rate,
        rate: o.rate,
        lowest_origin,
        cond_dense,
        random_best_cond_dense,
        warnings,
    })
}

/// The rest position must satisfy the nonlinear limits (torque, Cartesian), or no motion
/// from it can.
fn rest_is_feasible(model: &Model, o: &ExciteOptions, q0: &[f64]) -> Result<()> {
    let mut data = Data::new(model);
    if o.torque_limits {
        let mut g = vec![0.0; model.dof()];
        gravity_torque(model, &mut data, q0, &mut g);
        for (j, t) in g.iter().enumerate() {
            let lim = model.joint(j).limits.tau_max;
            if t.abs() >= lim {
                return Err(Error::setting(
                    "q0",
                    format!("holding q0 takes {t:.4} N m at joint {} (limit {lim}): no trajectory from it respects the torque limits", model.joint(j).name),
                ));
            }
        }
    }
    if o.cartesian.is_empty() {
        return Ok(());
    }
    let poses = frame_poses(model, &mut data, q0);
    for (j, p) in poses.iter().enumerate() {
        for (c, lo, hi) in o.cartesian.rows() {
            if p.pos[c] < lo || p.pos[c] > hi {
                return Err(Error::setting(
                    "cartesian",
                    format!(
                        "at q0 the origin of link {} has {} = {:.4} m, outside [{lo}, {hi}]: no trajectory from q0 respects the bounds",
                        model.joint(j).name,
                        ["x", "y", "z"][c],
                        p.pos[c]
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// `o.random` random series fitted to the limits (seeded), best first by the criterion, each
/// with its draw's index: the baseline of the output and the pool of starts.
fn random_pool(problem: &Problem, o: &ExciteOptions, check: &series::Basis, base_values: &[f64]) -> Vec<(usize, Vec<f64>, Figures)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(o.seed);
    let mut randoms: Vec<(usize, Vec<f64>, Figures)> = (0..o.random)
        .map(|k| {
            let mut x: Vec<f64> = (0..problem.series.n_free()).map(|_| rng.random_range(-1.0..1.0)).collect();
            make_feasible(problem, o, &mut x, check, f64::INFINITY);
            let f = figures(problem, o, &x, base_values);
            (k, x, f)
        })
        .collect();
    randoms.sort_by(|a, b| {
        if better(o.criterion, &a.2, &b.2) {
            std::cmp::Ordering::Less
        } else if better(o.criterion, &b.2, &a.2) {
            std::cmp::Ordering::Greater
        } else {
            std::cmp::Ordering::Equal
        }
    });
    randoms
}

/// One optimiser start from a random series (shrunk inside the optimiser's margin), through
/// the continuation stages, then scaled onto the limits of the check grid: the coefficients,
/// their figures and the start's record.
fn optimise_start(problem: &Problem, o: &ExciteOptions, check: &series::Basis, base_values: &[f64], random: &(usize, Vec<f64>, Figures), budget: Duration) -> (Vec<f64>, Figures, Start) {
    let t0 = Instant::now();
    let (draw, x_random, f_random) = random;
    let x0: Vec<f64> = x_random.iter().map(|c| c * (1.0 - 2.0 * o.margin)).collect();
    // Continuation on the softness of `cond` (see `Information::objective`).
    let stages: &[f64] = if o.criterion == Criterion::Cond { &[4.0, 16.0, 64.0] } else { &[0.0] };
    let (mut x, mut status, mut outer, mut inner) = (x0.clone(), String::new(), 0, 0);
    let (mut converged, mut fpr, mut violation) = (false, f64::INFINITY, f64::INFINITY);
    for &p in stages {
        problem.softness.set(p);
        match solver::solve(problem, &x, budget / stages.len() as u32) {
            Ok(s) => {
                x = s.x;
                status = s.status;
                outer += s.outer_iterations;
                inner += s.inner_iterations;
                (converged, fpr, violation) = (s.converged, s.fixed_point_residual, s.infeasibility);
            }
            Err(e) => {
                (status, converged) = (format!("failed: {e}"), false);
                break;
            }
        }
    }
    if x.iter().any(|v| !v.is_finite()) {
        x = x0;
    }
    make_feasible(problem, o, &mut x, check, 1.0);
    let f = figures(problem, o, &x, base_values);
    let start = Start {
        from_random: draw + 1,
        start_cond: f_random.cond,
        cond: f.cond,
        logdet: f.logdet,
        status,
        converged,
        fixed_point_residual: fpr,
        constraint_violation: violation,
        outer_iterations: outer,
        inner_iterations: inner,
        seconds: t0.elapsed().as_secs_f64(),
    };
    (x, f, start)
}

fn limit_use(problem: &Problem, x: &[f64], check: &series::Basis) -> Vec<[f64; 4]> {
    let model = problem.model;
    let n = model.dof();
    let [q, qd, qdd] = problem.states(x, check);
    let (_, tau) = problem.regressor(x, check, Coulomb::Sign);
    (0..n)
        .map(|j| {
            let l = model.joint(j).limits;
            let q0 = problem.series.q0[j];
            let mut u = [0.0f64; 4];
            for s in 0..check.t.len() {
                let v = q[s * n + j];
                let room = if v >= q0 { l.q_max - q0 } else { q0 - l.q_min };
                u[0] = u[0].max((v - q0).abs() / room);
                u[1] = u[1].max(qd[s * n + j].abs() / l.qd_max);
                u[2] = u[2].max(qdd[s * n + j].abs() / l.qdd_max);
                u[3] = u[3].max(tau[s * n + j].abs() / l.tau_max);
            }
            u
        })
        .collect()
}
