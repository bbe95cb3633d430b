//! The constrained optimiser: Optimization Engine's augmented Lagrangian method (ALM) with
//! PANOC inner solves (L-BFGS directions on the forward-backward envelope), a maintained
//! pure-Rust crate made for nonconvex problems with smooth costs and constraints
//! `F1(x) in C` (here `C` a box: every limit row in `[-1 + margin, 1 - margin]`).

use super::problem::Problem;
use optimization_engine::{
    alm::{AlmCache, AlmFactory, AlmOptimizer, AlmProblem, NO_JACOBIAN_MAPPING, NO_MAPPING},
    constraints::Rectangle,
    panoc::PANOCCache,
    SolverError,
};
use std::cell::{Cell, RefCell};
use std::time::Duration;

/// L-BFGS memory of the inner solver: 20 reached lower condition numbers than 10, 15 or 30
/// on the TX40 design (NOTES.md, "Exciting trajectories").
const LBFGS_MEMORY: usize = 20;
/// The inner solver's tolerance on the fixed-point residual: a start converged when its final
/// residual is below it (and the constraints hold to `1e-4`).
pub const EPSILON_TOLERANCE: f64 = 1e-5;

/// The augmented Lagrangian's initial penalty up to 6 harmonics (10 coefficients per joint).
const INITIAL_PENALTY: f64 = 10.0;

/// The initial penalty for `m` free coefficients per joint: [`INITIAL_PENALTY`] up to 10,
/// falling as `(10 / m)^2` beyond. With 10 and 20 harmonics a penalty of 10 held every start
/// at the first constrained stationary point near it (TX40, 20 harmonics, seeds 3 and 4:
/// 0.82 and 0.80 of the best random series' cond, "converged" in under a second); with the
/// lower penalty the iterates cross the limits early, while the penalty grows, and reach
/// 0.28-0.32 (NOTES.md, "Exciting trajectories"). Designs of 5 harmonics are unchanged.
fn initial_penalty(m: usize) -> f64 {
    INITIAL_PENALTY * (10.0 / m as f64).powi(2).min(1.0)
}

/// Where an optimiser stage stops: iteration counts (the same design on any machine under any
/// load), and a wall-clock limit that is only a safety stop (`None`: none).
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    pub outer_iterations: usize,
    pub inner_iterations: usize,
    /// Criterion evaluations (distinct points) the stage may use: its line searches make an
    /// iteration cost 2 to 8 of them, so this, not the iteration caps, bounds a stage's time.
    pub evaluations: usize,
    pub safety_limit: Option<Duration>,
}

/// The outcome of one start.
#[derive(Debug, Clone)]
pub struct Solve {
    pub x: Vec<f64>,
    pub outer_iterations: usize,
    pub inner_iterations: usize,
    pub status: String,
    /// Whether the optimiser reported convergence.
    pub converged: bool,
    /// The norm of the inner problem's fixed-point residual at the end (see
    /// [`EPSILON_TOLERANCE`]).
    pub fixed_point_residual: f64,
    /// Largest distance of `F1(x)` from `C` at the end (scaled units).
    pub infeasibility: f64,
    /// When the evaluation budget ended the solve: the best point evaluated within each of
    /// [`CANDIDATE_VIOLATIONS`] of the limits (the first is `x`), for the caller to scale
    /// onto the limits and compare. Empty otherwise.
    pub candidates: Vec<Vec<f64>>,
}

/// How far outside the limits (scaled units) a point cut off by the evaluation budget may
/// lie to be a candidate. The augmented Lagrangian approaches an active limit from outside,
/// so with `-ln det` (which grows with the amplitude) every iterate after the first steps
/// lies a little beyond it, and the best point strictly inside is the start: the scaling
/// onto the limits turns a point 1 % outside into one 1 % smaller.
pub const CANDIDATE_VIOLATIONS: [f64; 4] = [0.0, 1e-3, 1e-2, 1e-1];

/// Largest distance of the rows `r` outside `[lo, hi]`.
fn violation(r: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    r.iter().zip(lo.iter().zip(hi)).map(|(v, (a, b))| (a - v).max(v - b).max(0.0)).fold(0.0, f64::max)
}

/// The cost under the evaluation budget: once it is spent the cost returns an error, which
/// ends the solve wherever its line search stands, and the stage hands back the best points
/// it evaluated near the limits ([`CANDIDATE_VIOLATIONS`]; the margin of `C` is for the
/// iterates to approach them from inside, the final scaling onto the check grid absorbs the rest).
struct BudgetedCost<'a> {
    problem: &'a Problem<'a>,
    first: usize,
    evaluations: usize,
    spent: Cell<bool>,
    limits: (Vec<f64>, Vec<f64>),
    best: RefCell<[(f64, Vec<f64>); CANDIDATE_VIOLATIONS.len()]>,
    rows: RefCell<Vec<f64>>,
}

impl<'a> BudgetedCost<'a> {
    fn new(problem: &'a Problem<'a>, x0: &[f64], evaluations: usize) -> Self {
        BudgetedCost {
            problem,
            first: problem.evaluations.borrow().0,
            evaluations,
            spent: Cell::new(false),
            limits: problem.constraint_set_with(0.0),
            best: RefCell::new(CANDIDATE_VIOLATIONS.map(|_| (f64::INFINITY, x0.to_vec()))),
            rows: RefCell::new(vec![0.0; problem.n_constraints()]),
        }
    }

    fn cost(&self, u: &[f64], cost: &mut f64) -> Result<(), SolverError> {
        if self.problem.evaluations.borrow().0 - self.first >= self.evaluations {
            self.spent.set(true);
            return Err(SolverError::Cost("the evaluation budget is spent"));
        }
        *cost = self.problem.objective(u);
        if !cost.is_finite() {
            return Err(SolverError::Cost("the criterion is not finite (rank-deficient regressor)"));
        }
        let v = self.violation(u, &self.limits.0, &self.limits.1);
        for (tolerance, b) in CANDIDATE_VIOLATIONS.iter().zip(self.best.borrow_mut().iter_mut()) {
            if v <= *tolerance && *cost < b.0 {
                b.0 = *cost;
                b.1.copy_from_slice(u);
            }
        }
        Ok(())
    }

    fn violation(&self, u: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
        let mut r = self.rows.borrow_mut();
        self.problem.constraints(u, &mut r);
        violation(&r, lo, hi)
    }

    /// The solve the budget cut: the best points, the strictly feasible one first (`x`),
    /// without repeats; `lo`, `hi` the set `C` of the infeasibility.
    fn cut(&self, lo: &[f64], hi: &[f64]) -> Solve {
        let mut candidates: Vec<Vec<f64>> = Vec::new();
        for (_, c) in self.best.borrow().iter() {
            if !candidates.contains(c) {
                candidates.push(c.clone());
            }
        }
        let x = candidates[0].clone();
        Solve {
            infeasibility: self.violation(&x, lo, hi),
            x,
            candidates,
            outer_iterations: 0,
            inner_iterations: 0,
            status: "NotConvergedEvaluationBudget".into(),
            converged: false,
            fixed_point_residual: f64::NAN,
        }
    }
}

/// A box on the coefficients, ten times the start's largest per joint: the limits bound
/// every feasible series far inside it, and it keeps the inner solver's trial steps from
/// running off where `-ln det` is unbounded below (the penalty grows, but only after the step).
fn coefficient_box(problem: &Problem, x0: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let m = problem.series.per_joint();
    let (mut lo, mut hi) = (vec![0.0; x0.len()], vec![0.0; x0.len()]);
    for j in 0..problem.series.dof() {
        let r = 10.0 * x0[j * m..(j + 1) * m].iter().fold(1e-6f64, |a, v| a.max(v.abs()));
        lo[j * m..(j + 1) * m].fill(-r);
        hi[j * m..(j + 1) * m].fill(r);
    }
    (lo, hi)
}

/// Minimise the problem's objective from `x0` within `budget`.
pub fn solve(problem: &Problem, x0: &[f64], budget: Budget) -> Result<Solve, String> {
    let n1 = problem.n_constraints();
    let (lo, hi) = problem.constraint_set();
    let set_c = Rectangle::new(Some(&lo), Some(&hi));
    let (y_lo, y_hi) = (vec![-1e12; n1], vec![1e12; n1]);
    let budgeted = BudgetedCost::new(problem, x0, budget.evaluations);
    let f = |u: &[f64], cost: &mut f64| budgeted.cost(u, cost);
    let df = |u: &[f64], g: &mut [f64]| -> Result<(), SolverError> {
        problem.gradient(u, g);
        Ok(())
    };
    let f1 = |u: &[f64], out: &mut [f64]| -> Result<(), SolverError> {
        problem.constraints(u, out);
        Ok(())
    };
    let jf1t = |u: &[f64], d: &[f64], out: &mut [f64]| -> Result<(), SolverError> {
        problem.constraints_jacobian_t(u, d, out);
        Ok(())
    };
    let (x_lo, x_hi) = coefficient_box(problem, x0);
    let factory = AlmFactory::new(f, df, Some(f1), Some(jf1t), NO_MAPPING, NO_JACOBIAN_MAPPING, Some(set_c), 0);
    let alm_problem = AlmProblem::new(
        Rectangle::new(Some(&x_lo), Some(&x_hi)),
        Some(set_c),
        Some(Rectangle::new(Some(&y_lo), Some(&y_hi))),
        |u: &[f64], xi: &[f64], cost: &mut f64| factory.psi(u, xi, cost),
        |u: &[f64], xi: &[f64], grad: &mut [f64]| factory.d_psi(u, xi, grad),
        Some(f1),
        NO_MAPPING,
        n1,
        0,
    );
    let mut cache = AlmCache::new(PANOCCache::new(problem.n_free(), 1e-5, LBFGS_MEMORY), n1, 0);
    let mut optimizer = AlmOptimizer::new(&mut cache, alm_problem)
        .with_delta_tolerance(1e-4)
        .with_epsilon_tolerance(EPSILON_TOLERANCE)
        .with_max_outer_iterations(budget.outer_iterations)
        .with_max_inner_iterations(budget.inner_iterations)
        .with_initial_inner_tolerance(1e-2)
        .with_inner_tolerance_update_factor(0.2)
        .with_initial_penalty(initial_penalty(problem.series.per_joint()))
        .with_penalty_update_factor(5.0);
    if let Some(limit) = budget.safety_limit {
        optimizer = optimizer.with_max_duration(limit);
    }
    let mut x = x0.to_vec();
    // optimization_engine 0.12 panics ("last_problem_norm_fpr should not be negative") when
    // the time budget ends before its first inner iteration: caught here, so that no
    // dependency panics through idim; the start then counts as not solved.
    let solved = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| optimizer.solve(&mut x)));
    let r = match solved {
        Ok(Err(_)) if budgeted.spent.get() => return Ok(budgeted.cut(&lo, &hi)),
        Ok(r) => r.map_err(|e| format!("{e:?}"))?,
        Err(_) => return Err(format!("the safety time limit ({:.3} s) ended before the solver's first iteration", budget.safety_limit.unwrap_or_default().as_secs_f64())),
    };
    Ok(Solve {
        infeasibility: budgeted.violation(&x, &lo, &hi),
        x,
        outer_iterations: r.num_outer_iterations(),
        inner_iterations: r.num_inner_iterations(),
        status: format!("{:?}", r.exit_status()),
        converged: r.exit_status() == optimization_engine::core::ExitStatus::Converged,
        fixed_point_residual: r.last_problem_norm_fpr(),
        candidates: Vec::new(),
    })
}
