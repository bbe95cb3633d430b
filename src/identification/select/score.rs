//! The scores of a selection's candidates: each candidate's estimates, fitted without each
//! held-back span (or on all the estimation rows), predicting the held-back rows as every
//! candidate processes them: `held[c][y]`, the relative error [%] of candidate `c` on
//! candidate `y`'s rows, within the motion band (the residual averaged over blocks of half
//! a period of the band, [`error_pct`]).

use super::candidates::Observed;
use super::FOLDS;
use crate::identification::observation::Observation;
use nalgebra::{DMatrix, DVector};

/// The time of each row of an observation, and its experiment.
fn row_times(obs: &Observation) -> Vec<(usize, f64)> {
    let mut out = vec![(0, 0.0); obs.y.len()];
    for (e, x) in obs.experiments.iter().enumerate() {
        let m = x.t.len();
        for r in obs.experiment_rows(e) {
            out[r] = (e, x.t[(r - x.start) % m]);
        }
    }
    out
}

/// The held-back spans: per experiment `FOLDS` equal spans of the time every candidate keeps,
/// and the guard around each whose rows are not fitted on.
struct Folds {
    /// `spans[e][k]`.
    spans: Vec<Vec<(f64, f64)>>,
    guard: f64,
}

impl Folds {
    fn new(observations: &[&Observation], guard: f64) -> Folds {
        let experiments = observations[0].experiments.len();
        let spans = (0..experiments)
            .map(|e| {
                let a = observations.iter().map(|o| o.experiments[e].t[0]).fold(f64::NEG_INFINITY, f64::max);
                let b = observations.iter().map(|o| *o.experiments[e].t.last().expect("rows")).fold(f64::INFINITY, f64::min);
                let w = (b - a) / FOLDS as f64;
                (0..FOLDS).map(|k| (a + k as f64 * w, a + (k + 1) as f64 * w)).collect()
            })
            .collect();
        Folds { spans, guard }
    }
    /// The fold whose span holds a row, if any.
    fn held(&self, (e, t): (usize, f64)) -> Option<usize> {
        self.spans[e].iter().position(|&(a, b)| t >= a && t < b)
    }
    /// Whether a row is held back, or guarded, in fold `k`.
    fn excluded(&self, k: usize, (e, t): (usize, f64)) -> bool {
        let (a, b) = self.spans[e][k];
        t >= a - self.guard && t < b + self.guard
    }
}

/// The maximal runs of consecutive used rows of one joint to which `keep` gives the same
/// `Some(k)`: `(rows, joint, k)`. Over a run, every column of `W` is a contiguous slice (`W`
/// is column-major), which is what makes the products below sweep memory in order instead of
/// striding across the columns row by row.
fn runs<K: PartialEq + Copy>(obs: &Observation, keep: impl Fn(usize) -> Option<K>) -> Vec<(std::ops::Range<usize>, usize, K)> {
    let mut out: Vec<(std::ops::Range<usize>, usize, K)> = Vec::new();
    for r in 0..obs.y.len() {
        let Some(k) = keep(r).filter(|_| obs.used[r]) else { continue };
        match out.last_mut() {
            Some((rows, j, kk)) if rows.end == r && *j == obs.joint[r] && *kk == k => rows.end = r + 1,
            _ => out.push((r..r + 1, obs.joint[r], k)),
        }
    }
    out
}

/// The normal equations of the used rows a filter keeps, over the structural columns of each
/// row's joint.
fn gram(obs: &Observation, keep: impl Fn(usize) -> bool) -> (DMatrix<f64>, DVector<f64>) {
    let w = obs.w.dense().expect("a dense observation");
    let p = w.ncols();
    let (mut g, mut h) = (DMatrix::zeros(p, p), DVector::zeros(p));
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    for (rows, joint, ()) in runs(obs, |r| keep(r).then_some(())) {
        let cols = &obs.cols[joint];
        let y = &obs.y.as_slice()[rows.clone()];
        let column = |c: usize| &w.as_slice()[c * w.nrows() + rows.start..c * w.nrows() + rows.end];
        for (a, &i) in cols.iter().enumerate() {
            let wi = column(i);
            h[i] += dot(wi, y);
            for &j in &cols[a..] {
                g[(i, j)] += dot(wi, column(j));
            }
        }
    }
    g.fill_lower_triangle_with_upper_triangle();
    (g, h)
}

/// The least-squares estimate from normal equations, the columns scaled to unit norm and the
/// directions the rows do not excite (below 1e-10 of the largest) left at zero. A score needs
/// no more: the identification itself solves by QR.
fn solve_normal(g: &DMatrix<f64>, h: &DVector<f64>) -> DVector<f64> {
    let p = g.nrows();
    let d: Vec<f64> = (0..p).map(|i| if g[(i, i)] > 0.0 { 1.0 / g[(i, i)].sqrt() } else { 0.0 }).collect();
    let gs = DMatrix::from_fn(p, p, |i, j| g[(i, j)] * d[i] * d[j]);
    let hs = DVector::from_fn(p, |i, _| h[i] * d[i]);
    let svd = gs.svd(true, true);
    let tol = svd.singular_values.max() * 1e-10;
    let x = svd.solve(&hs, tol).unwrap_or_else(|_| DVector::zeros(p));
    DVector::from_fn(p, |i, _| x[i] * d[i])
}

/// Blocks of the held-back residual are this fraction of a period of the motion band `B`
/// long: `1 / (2 B)`. Measured on the defaults corpus (NOTES.md, "Scoring within the motion
/// band"): blocks of `1/(8 B)` and `1/(4 B)` mended fewer cases (15 and 16 within 1.25x of the
/// best hand setting, against 17), `1/B` and `2/B` spoiled the 1e-6 m EMPS (2.8x, 3.9x).
const BLOCKS_PER_PERIOD: f64 = 2.0;

/// Each experiment's block length [s]: [`BLOCKS_PER_PERIOD`] per period of its motion band;
/// none (every row its own block) when the band is not a positive number.
fn blocks(obs: &Observation) -> Vec<Option<f64>> {
    obs.experiments.iter().map(|x| (x.settled.excitation_hz > 0.0 && x.settled.excitation_hz.is_finite()).then(|| 1.0 / (BLOCKS_PER_PERIOD * x.settled.excitation_hz))).collect()
}

/// The relative error [%] over the used rows `keep` assigns an estimate to, of the residual
/// averaged over blocks of [`blocks`] (per experiment, joint and held-back span): the part
/// of it within the motion band. Every candidate's residual holds the same white torque
/// noise, which the plain mean square adds to each of them alike, so that their true
/// differences (the quantised EMPS: 2.6x in model error) became differences of 0.35 % in
/// the score; over a block the noise averages out and the model's error, which moves with
/// the motion, stays. Rows are joint-major within an experiment and in time order, so a
/// block is a run of consecutive rows.
fn error_pct(obs: &Observation, times: &[(usize, f64)], keep: impl Fn(usize) -> Option<usize>, chi: &[DVector<f64>]) -> f64 {
    let w = obs.w.dense().expect("a dense observation");
    // Each kept row's residual under its estimate, computed over runs of rows column by column.
    let mut residual = vec![f64::NAN; w.nrows()];
    for (rows, joint, k) in runs(obs, &keep) {
        let pred = &mut residual[rows.clone()];
        pred.fill(0.0);
        for &c in &obs.cols[joint] {
            let x = chi[k][c];
            for (p, wc) in pred.iter_mut().zip(&w.as_slice()[c * w.nrows() + rows.start..c * w.nrows() + rows.end]) {
                *p += wc * x;
            }
        }
        for (p, y) in pred.iter_mut().zip(&obs.y.as_slice()[rows]) {
            *p = y - *p;
        }
    }
    let block = blocks(obs);
    let (mut e, mut y) = (0.0, 0.0);
    // The block being summed: (experiment, joint, estimate, block index), residual sum, rows.
    type Run = ((usize, usize, usize, i64), f64, usize);
    let mut run: Option<Run> = None;
    let close = |run: Option<Run>, e: &mut f64| {
        if let Some((_, sum, rows)) = run {
            *e += sum * sum / rows as f64;
        }
    };
    for r in 0..w.nrows() {
        let Some(k) = keep(r).filter(|_| obs.used[r]) else { continue };
        let (x, t) = times[r];
        let index = block[x].map_or(r as i64, |b| (t / b).floor() as i64);
        let key = (x, obs.joint[r], k, index);
        if run.as_ref().is_some_and(|(current, _, _)| *current != key) {
            close(run.take(), &mut e);
        }
        let current = run.get_or_insert((key, 0.0, 0));
        current.1 += residual[r];
        current.2 += 1;
        y += obs.y[r] * obs.y[r];
    }
    close(run, &mut e);
    if y > 0.0 { 100.0 * (e / y).sqrt() } else { f64::NAN }
}

/// `held[c][y]` with contiguous spans of the estimation experiments held back in turn; the
/// guard is three time constants of the slowest filter among the candidates.
pub(super) fn held_out(observed: &[Observed]) -> Vec<Vec<f64>> {
    let slowest = observed
        .iter()
        .flat_map(|o| o.obs.experiments.iter().map(|x| x.settled.lowpass_cutoff.min(if x.settled.decimate > 1 { 0.4 / (x.settled.dt * x.settled.decimate as f64) } else { f64::INFINITY })))
        .fold(f64::INFINITY, f64::min);
    let folds = Folds::new(&observed.iter().map(|o| &o.obs).collect::<Vec<_>>(), 3.0 / slowest);
    let times: Vec<Vec<(usize, f64)>> = observed.iter().map(|o| row_times(&o.obs)).collect();
    let estimates: Vec<Vec<DVector<f64>>> = observed
        .iter()
        .zip(&times)
        .map(|(o, t)| {
            let (g, h) = gram(&o.obs, |_| true);
            (0..FOLDS)
                .map(|k| {
                    let (gk, hk) = gram(&o.obs, |r| folds.excluded(k, t[r]));
                    solve_normal(&(&g - gk), &(&h - hk))
                })
                .collect()
        })
        .collect();
    estimates.iter().map(|chi| observed.iter().zip(&times).map(|(y, t)| error_pct(&y.obs, t, |r| folds.held(t[r]), chi)).collect()).collect()
}

/// `held[c][y]`: candidate `c`'s estimate on all the estimation rows, on candidate `y`'s
/// processing of the validation experiments.
pub(super) fn on_validation(observed: &[Observed]) -> Vec<Vec<f64>> {
    let estimates: Vec<Vec<DVector<f64>>> = observed
        .iter()
        .map(|o| {
            let (g, h) = gram(&o.obs, |_| true);
            vec![solve_normal(&g, &h)]
        })
        .collect();
    let rows: Vec<(&Observation, Vec<(usize, f64)>)> = observed.iter().map(|y| y.validation.as_ref().expect("validation rows")).map(|v| (v, row_times(v))).collect();
    estimates.iter().map(|chi| rows.iter().map(|(v, t)| error_pct(v, t, |_| Some(0), chi)).collect()).collect()
}
