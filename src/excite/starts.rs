//! The optimiser's starts: each from one of the best random series, through the continuation
//! stages at the coarse rate, on its own thread; then the best refined at the criterion's
//! rate when that is finer. Every stop is a count of iterations (or a reported safety time
//! limit), so the same seed gives the same design on any machine, however many threads.

use super::limits::make_feasible;
use super::problem::Problem;
use super::series::{Basis, RestSeries};
use super::solver::{self, Budget};
use super::{better, coarse_rate, figures, Criterion, ExciteOptions, Figures, RandomSeries, Start};
use crate::dynamics::Coulomb;
use crate::model::Model;
use std::time::{Duration, Instant};

/// The refinement's caps: it starts from a converged coarse design, and each of its
/// evaluations costs `rate / coarse rate` times a start's.
const REFINE_OUTER: usize = 10;
const REFINE_INNER: usize = 50;
const REFINE_EVALUATIONS: usize = 200;

/// What every start shares.
pub(super) struct Setup<'a> {
    pub model: &'a Model,
    pub series: &'a RestSeries,
    pub columns: &'a [usize],
    pub options: &'a ExciteOptions,
    pub coulomb: Coulomb,
    pub base_values: &'a [f64],
}

/// The best design of the starts, and their records.
pub(super) struct Outcome {
    pub x: Vec<f64>,
    pub figures: Figures,
    pub starts: Vec<Start>,
    pub refine: Option<Start>,
}

/// How one run of the stages ended.
struct Record {
    status: String,
    stopped_by: &'static str,
    converged: bool,
    fixed_point_residual: f64,
    constraint_violation: f64,
    outer: usize,
    inner: usize,
    /// Points the evaluation budget left to compare (see [`solver::Solve::candidates`]).
    candidates: Vec<Vec<f64>>,
}

impl Setup<'_> {
    pub fn problem(&self, samples: usize) -> Problem<'_> {
        let o = self.options;
        let mut p = Problem::new(self.model, self.series.clone(), samples, o.criterion, self.columns.to_vec(), self.coulomb, o.torque_limits, &o.cartesian, o.margin);
        p.gradient = o.gradient;
        p
    }

    /// Samples per period of the starts.
    pub fn coarse_samples(&self, samples: usize) -> usize {
        let o = self.options;
        let coarse = (o.period * coarse_rate(o)).round() as usize;
        if coarse < samples && coarse * self.model.dof() >= 2 * self.columns.len() {
            coarse
        } else {
            samples
        }
    }

    /// Every start (in parallel), the best of them, and its refinement.
    pub fn run(&self, randoms: &[RandomSeries], full: &Problem, check: &Basis, deadline: Option<Instant>) -> Outcome {
        let o = self.options;
        let samples = full.samples();
        let coarse = self.coarse_samples(samples);
        let stages: &[f64] = if o.criterion == Criterion::Cond { &[4.0, 16.0, 64.0] } else { &[0.0] };
        let caps = (o.outer_iterations, o.inner_iterations, o.evaluations);
        let results = crate::parallel::map_indexed(randoms.len(), o.threads, |k| {
            let (draw, x_random, f_random) = &randoms[k];
            let problem = self.problem(coarse);
            let finer = (coarse < samples).then(|| self.problem(samples));
            let (x, f, mut start) = self.optimise(&problem, finer.as_ref().unwrap_or(&problem), check, x_random, stages, caps, deadline);
            start.from_random = draw + 1;
            start.start_cond = f_random.cond;
            (x, f, start)
        });
        let mut starts = Vec::with_capacity(results.len());
        let mut best: Option<(Vec<f64>, Figures)> = None;
        for (x, f, start) in results {
            starts.push(start);
            if best.as_ref().is_none_or(|(_, b)| better(o.criterion, &f, b)) {
                best = Some((x, f));
            }
        }
        let (mut x, mut figures) = best.expect("at least one start");
        let mut refine = None;
        if coarse < samples {
            let last = &stages[stages.len() - 1..];
            // About one start's cost: each evaluation is `samples / coarse` times dearer.
            let evaluations = (o.evaluations * coarse / samples).clamp(10, REFINE_EVALUATIONS);
            let caps = (o.outer_iterations.min(REFINE_OUTER), o.inner_iterations.min(REFINE_INNER), evaluations);
            let (xr, fr, mut start) = self.optimise(full, full, check, &x, last, caps, deadline);
            start.start_cond = figures.cond;
            if better(o.criterion, &fr, &figures) {
                (x, figures) = (xr, fr);
            }
            refine = Some(start);
        }
        Outcome { x, figures, starts, refine }
    }

    /// The stages on `problem` from `x_start` (shrunk inside the optimiser's margin), then
    /// scaled onto the limits of the check grid, with figures at `full`'s rate.
    #[allow(clippy::too_many_arguments)]
    fn optimise(&self, problem: &Problem, full: &Problem, check: &Basis, x_start: &[f64], stages: &[f64], caps: (usize, usize, usize), deadline: Option<Instant>) -> (Vec<f64>, Figures, Start) {
        let t0 = Instant::now();
        let o = self.options;
        let x0: Vec<f64> = x_start.iter().map(|c| c * (1.0 - 2.0 * o.margin)).collect();
        let (mut x, mut r) = stages_from(problem, &x0, stages, caps, deadline);
        if x.iter().any(|v| !v.is_finite()) {
            x = x0;
        }
        let mut candidates = std::mem::take(&mut r.candidates);
        if candidates.is_empty() {
            candidates.push(x);
        }
        let (x, f) = self.best_scaled(full, check, candidates);
        let (evaluations, gradients) = *problem.evaluations.borrow();
        let start = Start {
            from_random: 0,
            rate: problem.samples() as f64 / o.period,
            start_cond: f64::NAN,
            cond: f.cond,
            logdet: f.logdet,
            status: r.status,
            stopped_by: r.stopped_by.to_string(),
            converged: r.converged,
            fixed_point_residual: r.fixed_point_residual,
            constraint_violation: r.constraint_violation,
            outer_iterations: r.outer,
            inner_iterations: r.inner,
            evaluations,
            gradients,
            seconds: t0.elapsed().as_secs_f64(),
        };
        (x, f, start)
    }

    /// Each candidate scaled onto the limits of the check grid, and the best of them by the
    /// criterion, with its figures at `full`'s rate.
    fn best_scaled(&self, full: &Problem, check: &Basis, candidates: Vec<Vec<f64>>) -> (Vec<f64>, Figures) {
        let o = self.options;
        let mut best: Option<(Vec<f64>, Figures)> = None;
        for mut x in candidates {
            make_feasible(full, o, &mut x, check, 1.0);
            let f = figures(full, o, &x, self.base_values);
            if best.as_ref().is_none_or(|(_, b)| better(o.criterion, &f, b)) {
                best = Some((x, f));
            }
        }
        best.expect("at least one candidate")
    }
}

/// The continuation on the softness of `cond` (see `Information::objective`): one solve per
/// stage, each from the last.
fn stages_from(problem: &Problem, x0: &[f64], stages: &[f64], (outer, inner, budget_evaluations): (usize, usize, usize), deadline: Option<Instant>) -> (Vec<f64>, Record) {
    let mut x = x0.to_vec();
    let mut r = Record { status: String::new(), stopped_by: "iteration cap", converged: false, fixed_point_residual: f64::INFINITY, constraint_violation: f64::INFINITY, outer: 0, inner: 0, candidates: Vec::new() };
    for &p in stages {
        let safety_limit = match deadline.map(|d| d.checked_duration_since(Instant::now())) {
            None => None,
            Some(Some(left)) if left > Duration::ZERO => Some(left),
            Some(_) => {
                (r.status, r.stopped_by, r.converged) = ("NotConvergedOutOfTime".into(), "safety time limit", false);
                break;
            }
        };
        problem.softness.set(p);
        let used = problem.evaluations.borrow().0;
        let evaluations = budget_evaluations.saturating_sub(used);
        if evaluations == 0 {
            break;
        }
        match solver::solve(problem, &x, Budget { outer_iterations: outer, inner_iterations: inner, evaluations, safety_limit }) {
            Ok(s) => {
                x = s.x;
                r.candidates = s.candidates;
                r.outer += s.outer_iterations;
                r.inner += s.inner_iterations;
                r.stopped_by = if s.converged {
                    "converged"
                } else if s.status.contains("OutOfTime") {
                    "safety time limit"
                } else if s.status.contains("EvaluationBudget") {
                    "evaluation budget"
                } else {
                    "iteration cap"
                };
                (r.status, r.converged, r.fixed_point_residual, r.constraint_violation) = (s.status, s.converged, s.fixed_point_residual, s.infeasibility);
            }
            Err(e) => {
                let timed = deadline.is_some_and(|d| Instant::now() >= d);
                (r.status, r.converged) = (format!("failed: {e}"), false);
                r.stopped_by = if timed { "safety time limit" } else { "failed" };
                break;
            }
        }
        if r.stopped_by == "safety time limit" || r.stopped_by == "evaluation budget" {
            break;
        }
    }
    (x, r)
}
