//! BIRDy's figures of merit over the runs of one method at one noise level, and `e_beta`,
//! the parameter error in torque units that parameters whose true value is zero cannot
//! dominate.

use serde::Serialize;

/// One method's estimate on one dataset.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The estimate; `None` when the method failed on this dataset (`error` says why).
    pub values: Option<Vec<f64>>,
    /// Where an iterative method started (the same draw serves every method's convergence test).
    pub start: Vec<f64>,
    pub seconds: f64,
    pub iterations: usize,
    pub simulations: usize,
    /// The iteration budget stopped it before its tolerance.
    pub budget_stopped: bool,
    pub error: Option<String>,
}

/// One method at one level, as BIRDy reports it, and `e_beta`.
#[derive(Debug, Clone, Serialize)]
pub struct MethodSummary {
    pub method: String,
    /// Runs with `||beta - beta*|| <= 50 ||beta0 - beta*||` (BIRDy's test), in %.
    pub converged_pct: f64,
    /// Mean over the converged runs of `(2/b) sum |beta_i - beta*_i| / (|beta*_i| + |beta_i|)`, in %.
    pub d_beta_pct: f64,
    /// Mean over the converged runs of `||S (beta - beta*)|| / ||S beta*||`, `S` the column
    /// norms of the noise-free closed loop's regressor, in %.
    pub e_beta_pct: f64,
    /// `e_beta` of the mean estimate over the converged runs: the bias that averaging over
    /// datasets leaves (`e_beta_pct` holds the bias and the spread of one dataset's estimate).
    pub e_beta_of_mean_pct: f64,
    /// `||W* (beta_mean - beta*)|| / ||W* beta*||` on the noise-free closed loop's states, in %.
    pub d_tau_pct: f64,
    /// `||q(beta_mean) - q*|| / ||q*||`: the closed loop simulated with the mean estimate
    /// against the noise-free one, in %.
    pub d_q_pct: f64,
    /// Why `d_q_pct` is absent (null): the mean estimate is no robot that can be simulated
    /// (an unconstrained mean whose inertia matrix is indefinite on the path, for instance).
    pub d_q_unavailable: Option<String>,
    pub seconds_per_estimate: f64,
    pub iterations: f64,
    pub simulations: f64,
    /// Runs the iteration budget stopped, runs that failed (with the first failure's message).
    pub budget_stops: usize,
    pub failures: usize,
    pub first_failure: Option<String>,
    pub runs: usize,
    /// The mean estimate over the converged runs.
    #[serde(skip)]
    pub mean: Vec<f64>,
}

/// BIRDy's convergence test.
pub fn converged(values: &[f64], start: &[f64], truth: &[f64]) -> bool {
    dist(values, truth) <= 50.0 * dist(start, truth)
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt()
}

/// `(2/b) sum |beta_i - beta*_i| / (|beta*_i| + |beta_i|)` (a term is 0 when both are 0).
pub fn d_beta(values: &[f64], truth: &[f64]) -> f64 {
    let sum: f64 = values.iter().zip(truth).map(|(v, t)| if v.abs() + t.abs() > 0.0 { (v - t).abs() / (v.abs() + t.abs()) } else { 0.0 }).sum();
    2.0 * sum / truth.len() as f64
}

/// `||S (beta - beta*)|| / ||S beta*||`.
pub fn e_beta(values: &[f64], truth: &[f64], scale: &[f64]) -> f64 {
    let num: f64 = values.iter().zip(truth).zip(scale).map(|((v, t), s)| (s * (v - t)).powi(2)).sum();
    let den: f64 = truth.iter().zip(scale).map(|(t, s)| (s * t).powi(2)).sum();
    (num / den).sqrt()
}

/// The summary of `runs` (d_tau and d_q are filled by the caller from `mean`).
pub fn summarise(method: &str, runs: &[RunResult], truth: &[f64], scale: &[f64]) -> MethodSummary {
    let ok: Vec<&Vec<f64>> = runs.iter().filter_map(|r| r.values.as_ref().filter(|v| converged(v, &r.start, truth))).collect();
    let mean_of = |f: &dyn Fn(&RunResult) -> f64| runs.iter().filter(|r| r.values.is_some()).map(f).fold(0.0, |a, b| a + b) / runs.iter().filter(|r| r.values.is_some()).count().max(1) as f64;
    let k = ok.len().max(1) as f64;
    let mut mean = vec![0.0; truth.len()];
    for v in &ok {
        for (m, x) in mean.iter_mut().zip(v.iter()) {
            *m += x / k;
        }
    }
    let nan_if_none = |x: f64| if ok.is_empty() { f64::NAN } else { x };
    MethodSummary {
        method: method.to_string(),
        converged_pct: 100.0 * ok.len() as f64 / runs.len().max(1) as f64,
        d_beta_pct: nan_if_none(100.0 * ok.iter().map(|v| d_beta(v, truth)).sum::<f64>() / k),
        e_beta_pct: nan_if_none(100.0 * ok.iter().map(|v| e_beta(v, truth, scale)).sum::<f64>() / k),
        e_beta_of_mean_pct: nan_if_none(100.0 * e_beta(&mean, truth, scale)),
        d_tau_pct: f64::NAN,
        d_q_pct: f64::NAN,
        d_q_unavailable: None,
        seconds_per_estimate: mean_of(&|r| r.seconds),
        iterations: mean_of(&|r| r.iterations as f64),
        simulations: mean_of(&|r| r.simulations as f64),
        budget_stops: runs.iter().filter(|r| r.budget_stopped).count(),
        failures: runs.iter().filter(|r| r.values.is_none()).count(),
        first_failure: runs.iter().find_map(|r| r.error.clone()),
        runs: runs.len(),
        mean,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn d_beta_counts_a_zero_truth_as_one_whatever_the_estimate() {
        // A true zero estimated as 1e-9 adds 1 to the sum: d_beta = 2/b.
        assert!((d_beta(&[1.0, 1e-9], &[1.0, 0.0]) - 1.0).abs() < 1e-12);
        assert_eq!(d_beta(&[1.0, 0.0], &[1.0, 0.0]), 0.0);
        // e_beta does not: the scaled error is tiny.
        assert!(e_beta(&[1.0, 1e-9], &[1.0, 0.0], &[1.0, 1.0]) < 1e-8);
    }

    #[test]
    fn birdys_convergence_test() {
        assert!(converged(&[1.5], &[1.1], &[1.0]));
        assert!(!converged(&[6.1], &[1.1], &[1.0]));
    }
}
