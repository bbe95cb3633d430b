//! The fit of parameters on an observation ([`Fit`]): the relative error `100 ||Y - W chi|| /
//! ||Y||` (paper eq. 10), per joint and per experiment, the residual's standard deviation; on
//! a dense `W` from its rows, on a factored one from each block's factor.

use super::{Observation, ObservationMatrix};
use nalgebra::DVector;

/// Fit statistics of parameters on one data set.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Fit {
    /// `100 ||Y - W chi|| / ||Y||`.
    pub relative_error_pct: f64,
    pub error_norm: f64,
    /// Sample standard deviation of the residual.
    pub residual_std: f64,
    pub condition_number: f64,
    pub rows: usize,
    /// Per joint: relative error (%) and RMS residual.
    pub per_joint: Vec<JointFit>,
    /// Per experiment: relative error (%).
    pub per_experiment: Vec<ExperimentFit>,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct JointFit {
    pub joint: usize,
    pub relative_error_pct: f64,
    pub rms: f64,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct ExperimentFit {
    pub name: String,
    pub relative_error_pct: f64,
    pub rows: usize,
}

/// `100 sqrt(sum e^2 / sum y^2)` over `rows`: 0 when both are zero there, NaN (undefined,
/// printed as such) when only `y` is.
pub(super) fn relative_pct(e: &DVector<f64>, y: &DVector<f64>, rows: impl Iterator<Item = usize>) -> f64 {
    let (mut en, mut yn) = (0.0, 0.0);
    for r in rows {
        en += e[r] * e[r];
        yn += y[r] * y[r];
    }
    pct_of(en, yn)
}

pub(super) fn fit_of(obs: &Observation, values: &[f64], n: usize, condition_number: f64) -> Fit {
    let ObservationMatrix::Dense(w) = &obs.w else { return fit_of_factors(obs, values, n, condition_number) };
    let est = w * DVector::from_column_slice(values);
    let e = &obs.y - &est;
    let rows = obs.used_rows();
    let mean = e.sum() / rows as f64;
    let per_joint = (0..n)
        .map(|j| {
            let en: f64 = obs.joint_rows(j).map(|r| e[r] * e[r]).sum::<f64>();
            let used = obs.joint_rows(j).filter(|r| obs.used[*r]).count();
            JointFit { joint: j + 1, relative_error_pct: relative_pct(&e, &obs.y, obs.joint_rows(j)), rms: (en / used.max(1) as f64).sqrt() }
        })
        .collect();
    let per_experiment = (0..obs.experiments.len())
        .map(|x| {
            let r = obs.experiment_rows(x);
            ExperimentFit { name: obs.experiments[x].name.clone(), relative_error_pct: relative_pct(&e, &obs.y, r.clone()), rows: r.filter(|r| obs.used[*r]).count() }
        })
        .collect();
    Fit {
        relative_error_pct: 100.0 * e.norm() / obs.y.norm(),
        error_norm: e.norm(),
        residual_std: (e.iter().zip(&obs.used).filter(|(_, u)| **u).map(|(v, _)| (v - mean).powi(2)).sum::<f64>() / (rows - 1) as f64).sqrt(),
        condition_number,
        rows,
        per_joint,
        per_experiment,
    }
}

/// `100 sqrt(en / yn)`: 0 when both are zero, NaN when only `yn` is.
pub(super) fn pct_of(en: f64, yn: f64) -> f64 {
    if yn > 0.0 {
        100.0 * (en / yn).sqrt()
    } else if en == 0.0 {
        0.0
    } else {
        f64::NAN
    }
}

/// [`fit_of`] of a factored observation: each block's residual from its factor.
pub(super) fn fit_of_factors(obs: &Observation, values: &[f64], n: usize, condition_number: f64) -> Fit {
    let ObservationMatrix::Factored { blocks, .. } = &obs.w else { unreachable!("a factored observation") };
    let yy = |r: std::ops::Range<usize>| obs.y.rows(r.start, r.len()).norm_squared();
    // Per experiment and joint (block e n + j, the order of `row_blocks`): the residual's
    // square norm, y's, the residual's sum, the rows used.
    let all: Vec<Vec<(f64, f64, f64, usize)>> = (0..obs.experiments.len())
        .map(|e| {
            (0..n)
                .map(|j| {
                    let b = &blocks[e * n + j];
                    assert_eq!(b.rows, obs.rows_of(e, j), "factored blocks in row order");
                    (b.residual_sq(values), yy(b.rows.clone()), b.residual_sum(values), b.used)
                })
                .collect()
        })
        .collect();
    let per_joint = (0..n)
        .map(|j| {
            let (en, yn, used) = all.iter().fold((0.0, 0.0, 0), |(a, b, u), x| (a + x[j].0, b + x[j].1, u + x[j].3));
            JointFit { joint: j + 1, relative_error_pct: pct_of(en, yn), rms: (en / used.max(1) as f64).sqrt() }
        })
        .collect();
    let per_experiment = all
        .iter()
        .enumerate()
        .map(|(e, x)| {
            let (en, yn, used) = x.iter().fold((0.0, 0.0, 0), |(a, b, u), s| (a + s.0, b + s.1, u + s.3));
            ExperimentFit { name: obs.experiments[e].name.clone(), relative_error_pct: pct_of(en, yn), rows: used }
        })
        .collect();
    let rows = obs.used_rows();
    let (en, sum) = all.iter().flatten().fold((0.0, 0.0), |(a, b), s| (a + s.0, b + s.2));
    let mean = sum / rows as f64;
    Fit {
        relative_error_pct: 100.0 * en.sqrt() / obs.y.norm(),
        error_norm: en.sqrt(),
        residual_std: ((en - rows as f64 * mean * mean).max(0.0) / (rows - 1) as f64).sqrt(),
        condition_number,
        rows,
        per_joint,
        per_experiment,
    }
}
