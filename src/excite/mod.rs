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
mod limits;
mod options;
mod starts;
pub mod gradient;
pub mod output;
pub mod problem;
pub mod series;
pub mod solver;
mod verdict;

pub use criterion::{Criterion, Information};
pub use gradient::Gradient;
pub use options::{coarse_rate, ExciteOptions, EVALUATIONS, INNER_ITERATIONS, OUTER_ITERATIONS};
pub use problem::{Cartesian, Problem};
pub use series::RestSeries;

use crate::base::{BaseOptions, BaseParameters};
use crate::dynamics::Coulomb;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::trajectory::Fourier;
use rand::{Rng, SeedableRng};
use std::time::{Duration, Instant};

/// The figures of one trajectory, all with `sign` friction, over the `rate` samples.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Figures {
    /// Condition number of the column-equilibrated base regressor.
    pub cond: f64,
    /// Condition number in SI units, unscaled.
    pub cond_unscaled: f64,
    /// `ln det W'W`.
    pub logdet: f64,
    /// BIRDy's `cond(W'W) + 100 / sigma_min(W)` (unscaled).
    pub birdy: f64,
    /// Predicted `%sigma` of every base parameter (`None` where the value is 0).
    pub percent_sigma: Vec<Option<f64>>,
    /// Median of the defined `%sigma`.
    pub median_percent_sigma: f64,
}

/// One optimiser start (or the refinement of the best at the criterion's rate).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Start {
    /// The random series it started from (1-based draw), `0` for the refinement.
    pub from_random: usize,
    /// Samples per second it was optimised at.
    pub rate: f64,
    pub start_cond: f64,
    pub cond: f64,
    pub logdet: f64,
    /// The optimiser's last exit status.
    pub status: String,
    /// What ended it: `"converged"`, `"iteration cap"`, `"safety time limit"` or `"failed"`.
    pub stopped_by: String,
    /// Whether the last stage's optimiser converged.
    pub converged: bool,
    /// Its final fixed-point residual (converged below 1e-5) and the largest violation of a
    /// limit row (scaled units, before the final scaling onto the limits).
    pub fixed_point_residual: f64,
    pub constraint_violation: f64,
    pub outer_iterations: usize,
    pub inner_iterations: usize,
    /// Criterion and gradient evaluations.
    pub evaluations: usize,
    pub gradients: usize,
    /// Wall-clock time (the only figure that varies between runs; the JSON keeps it apart).
    #[serde(skip)]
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
    /// The best start refined at the criterion's rate (when the starts ran at a coarser one).
    pub refine: Option<Start>,
    /// Whether a safety time limit ended any start.
    pub stopped_by_time_limit: bool,
    /// Criterion and gradient evaluations of the optimiser.
    pub evaluations: usize,
    pub gradients: usize,
    pub seconds: f64,
    /// Base parameter names, their columns in the standard regressor, and the model's base values.
    pub names: Vec<String>,
    pub columns: Vec<usize>,
    pub base_values: Vec<f64>,
    /// Peak of each of the model's limits' use over the check grid, per joint: `[position,
    /// velocity, acceleration, torque]` as fractions of the limit (position: of the way from
    /// `q0` to the end it heads for), `None` where there is no such limit.
    pub limit_use: Vec<[Option<f64>; 4]>,
    /// The fraction of every limit the design was allowed.
    pub range_fraction: f64,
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

pub(crate) fn figures(problem: &Problem, o: &ExciteOptions, x: &[f64], base_values: &[f64]) -> Figures {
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
    Figures { cond: info.cond(), cond_unscaled: info.cond_unscaled(), logdet: info.logdet(), birdy: info.birdy(), percent_sigma, median_percent_sigma: median }
}

/// Whether `a` is better than `b` by the criterion.
pub(crate) fn better(c: Criterion, a: &Figures, b: &Figures) -> bool {
    match c {
        Criterion::Cond => a.cond < b.cond,
        Criterion::Logdet => a.logdet > b.logdet,
        Criterion::Birdy => a.birdy < b.birdy,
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
    let q0 = options::check_options(model, o)?;
    let limited = limits::with_range_fraction(model, o.range_fraction, &q0)?;
    let n = model.dof();
    let series = RestSeries::new(o.period, q0.clone(), o.harmonics)?;
    let base = BaseParameters::compute(model, &BaseOptions::default())?;
    let base_values = base.base_values(&model.standard_parameters());
    let samples = (o.period * o.rate).round() as usize;
    if samples * n < base.rank() {
        return Err(Error::setting("rate", format!("{samples} samples x {n} joints cannot determine {} base parameters", base.rank())));
    }
    let setup = starts::Setup { model: &limited, series: &series, columns: &base.independent, options: o, coulomb: smoothing(&limited), base_values: &base_values };
    let problem = setup.problem(samples);
    let check_rate = o.check_rate.max(1000.0).max(10.0 * o.rate);
    let check = series.basis(((o.period * check_rate).round() as usize).max(samples));
    limits::rest_is_feasible(&limited, o, &q0)?;
    let (randoms, best_random, random_median_cond) = baseline(&setup, &problem, &check);
    let (random_best, random_best_x) = (randoms[best_random].2.clone(), randoms[best_random].1.clone());
    let deadline = o.max_seconds.map(|s| started + Duration::from_secs_f64(s));
    let outcome = setup.run(&randoms[..o.starts], &problem, &check, deadline);
    let (mut x, mut fig) = (outcome.x, outcome.figures);
    // Never hand back something worse than the best random series.
    if better(o.criterion, &random_best, &fig) {
        x = random_best_x.clone();
        fig = random_best.clone();
    }
    let stopped_by_time_limit = outcome.starts.iter().chain(&outcome.refine).any(|s| s.stopped_by == "safety time limit");
    let warnings = verdict::judge(model, o, series.wf, &base.names, &base_values, &fig, &random_best, &outcome.starts)?;
    let limit_use = limits::limit_use(&problem, model, &x, &check);
    let lowest_origin = (!o.cartesian.is_empty()).then(|| problem.origins(&x, &check).iter().map(|p| p[2]).fold(f64::INFINITY, f64::min));
    let dense_cond = |x: &[f64]| Information::of(&problem.regressor(x, &check, Coulomb::Sign).0).cond();
    let (cond_dense, random_best_cond_dense) = (dense_cond(&x), dense_cond(&random_best_x));
    let all = outcome.starts.iter().chain(&outcome.refine);
    let (evaluations, gradients) = all.fold((0, 0), |(e, g), s| (e + s.evaluations, g + s.gradients));
    Ok(Design {
        trajectory: series.trajectory(&x),
        series,
        x,
        criterion: o.criterion,
        figures: fig,
        random_best,
        random_median_cond,
        random_best_x,
        random: o.random,
        starts: outcome.starts,
        refine: outcome.refine,
        stopped_by_time_limit,
        evaluations,
        gradients,
        seconds: started.elapsed().as_secs_f64(),
        names: base.names.clone(),
        columns: base.independent.clone(),
        base_values,
        limit_use,
        range_fraction: o.range_fraction,
        check_rate,
        rate: o.rate,
        lowest_origin,
        cond_dense,
        random_best_cond_dense,
        warnings,
    })
}

impl Design {
    /// `cond` of the column-scaled base regressor (`sign` friction) sampled at `rate` over
    /// one period: the figure of a file written at that rate.
    pub fn cond_at(&self, model: &Model, rate: f64) -> f64 {
        let samples = ((self.series.period() * rate).round() as usize).max(1);
        let p = Problem::new(model, self.series.clone(), samples, self.criterion, self.columns.clone(), Coulomb::Sign, false, &Cartesian::default(), 0.0);
        Information::of(&p.regressor(&self.x, &p.basis, Coulomb::Sign).0).cond()
    }
}

/// A random series: its draw's index, its coefficients fitted to the limits, its figures.
pub(crate) type RandomSeries = (usize, Vec<f64>, Figures);

/// The random series, ranked at the starts' rate (so that a finer criterion rate starts from
/// the same series) with their figures at the criterion's; the best of them at the
/// criterion's rate (the baseline) and their median `cond`.
fn baseline(setup: &starts::Setup, problem: &Problem, check: &series::Basis) -> (Vec<RandomSeries>, usize, f64) {
    let o = setup.options;
    let coarse = setup.problem(setup.coarse_samples(problem.samples()));
    let mut randoms = random_pool(&coarse, o, check, setup.base_values);
    if coarse.samples() < problem.samples() {
        randoms.iter_mut().for_each(|r| r.2 = figures(problem, o, &r.1, setup.base_values));
    }
    let best = (0..randoms.len()).fold(0, |b, k| if better(o.criterion, &randoms[k].2, &randoms[b].2) { k } else { b });
    let mut conds: Vec<f64> = randoms.iter().map(|r| r.2.cond).collect();
    conds.sort_by(f64::total_cmp);
    let median = conds[conds.len() / 2];
    (randoms, best, median)
}

/// `o.random` random series fitted to the limits (seeded), best first by the criterion, each
/// with its draw's index: the baseline of the output and the pool of starts.
fn random_pool(problem: &Problem, o: &ExciteOptions, check: &series::Basis, base_values: &[f64]) -> Vec<RandomSeries> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(o.seed);
    let mut randoms: Vec<RandomSeries> = (0..o.random)
        .map(|k| {
            let mut x: Vec<f64> = (0..problem.series.n_free()).map(|_| rng.random_range(-1.0..1.0)).collect();
            limits::make_feasible(problem, o, &mut x, check, f64::INFINITY);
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

