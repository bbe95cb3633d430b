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
    /// The spans of the candidates' observations; the guard is three time constants of the
    /// slowest filter among them.
    fn of(observed: &[Observed]) -> Folds {
        let slowest = observed
            .iter()
            .flat_map(|o| o.obs.experiments.iter().map(|x| x.settled.lowpass_cutoff.min(if x.settled.decimate > 1 { 0.4 / (x.settled.dt * x.settled.decimate as f64) } else { f64::INFINITY })))
            .fold(f64::INFINITY, f64::min);
        Folds::new(&observed.iter().map(|o| &o.obs).collect::<Vec<_>>(), 3.0 / slowest)
    }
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
    let dot = crate::linalg::dot;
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
///
/// By Cholesky when the scaled matrix is certainly conditioned below 1e10, so that no
/// direction falls below the threshold (its largest eigenvalue is at most its trace, `p`;
/// its smallest at least `1 / ||L^-1||_F^2`): the same estimate as the truncated SVD's to
/// round-off, at a twentieth of the cost (the SVDs were half of the scores' time on the
/// real TX40 log). Else by the SVD.
fn solve_normal(g: &DMatrix<f64>, h: &DVector<f64>) -> DVector<f64> {
    let p = g.nrows();
    let d: Vec<f64> = (0..p).map(|i| if g[(i, i)] > 0.0 { 1.0 / g[(i, i)].sqrt() } else { 0.0 }).collect();
    let gs = DMatrix::from_fn(p, p, |i, j| g[(i, j)] * d[i] * d[j]);
    let hs = DVector::from_fn(p, |i, _| h[i] * d[i]);
    if let Some(ch) = gs.clone().cholesky() {
        let inverse_norm = ch.l().solve_lower_triangular(&DMatrix::identity(p, p)).map(|l| l.norm_squared());
        if inverse_norm.is_some_and(|n| p as f64 * n < 1e10) {
            let x = ch.solve(&hs);
            return DVector::from_fn(p, |i, _| x[i] * d[i]);
        }
    }
    let x = solve_by_svd(gs, &hs);
    DVector::from_fn(p, |i, _| x[i] * d[i])
}

/// The scaled normal equations solved by the SVD, the directions below 1e-10 of the largest
/// singular value left at zero.
fn solve_by_svd(gs: DMatrix<f64>, hs: &DVector<f64>) -> DVector<f64> {
    let p = gs.nrows();
    let svd = gs.svd(true, true);
    let tol = svd.singular_values.max() * 1e-10;
    svd.solve(hs, tol).unwrap_or_else(|_| DVector::zeros(p))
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

/// Rows of a run whose residuals are computed together: each column's part is read once for
/// every estimate while it is in the first-level cache.
const CHUNK: usize = 256;

/// The relative error [%] of each estimate `chis[e]` (one per held-back span, picked by
/// `keep`) over the used rows `keep` assigns a span to, of the residual averaged over blocks
/// of [`blocks`] (per experiment, joint and held-back span): the part of it within the motion
/// band. Every candidate's residual holds the same white torque noise, which the plain mean
/// square adds to each of them alike, so that their true differences (the quantised EMPS:
/// 2.6x in model error) became differences of 0.35 % in the score; over a block the noise
/// averages out and the model's error, which moves with the motion, stays.
fn errors_pct(obs: &Observation, times: &[(usize, f64)], keep: impl Fn(usize) -> Option<usize>, chis: &[&[DVector<f64>]]) -> Vec<f64> {
    let w = obs.w.dense().expect("a dense observation");
    let m = w.nrows();
    // Each kept row's residual under each estimate (estimate-major), over runs of rows a chunk
    // at a time and column by column (the sum in the columns' order, as a row's product).
    let mut residual = vec![f64::NAN; m * chis.len()];
    for (rows, joint, k) in runs(obs, &keep) {
        for c0 in rows.clone().step_by(CHUNK) {
            let chunk = c0..(c0 + CHUNK).min(rows.end);
            for e in 0..chis.len() {
                residual[e * m + chunk.start..e * m + chunk.end].fill(0.0);
            }
            for &c in &obs.cols[joint] {
                let wc = &w.as_slice()[c * m + chunk.start..c * m + chunk.end];
                for (e, chi) in chis.iter().enumerate() {
                    let x = chi[k][c];
                    for (p, v) in residual[e * m + chunk.start..e * m + chunk.end].iter_mut().zip(wc) {
                        *p += v * x;
                    }
                }
            }
            for e in 0..chis.len() {
                for (p, y) in residual[e * m + chunk.start..e * m + chunk.end].iter_mut().zip(&obs.y.as_slice()[chunk.clone()]) {
                    *p = y - *p;
                }
            }
        }
    }
    residual.chunks(m.max(1)).take(chis.len()).map(|r| in_band_pct(obs, times, &keep, r)).collect()
}

/// [`errors_pct`] of one estimate's residual on each row. Rows are joint-major within an
/// experiment and in time order, so a block is a run of consecutive rows.
fn in_band_pct(obs: &Observation, times: &[(usize, f64)], keep: impl Fn(usize) -> Option<usize>, residual: &[f64]) -> f64 {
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
    for r in 0..residual.len() {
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

/// The scores of the candidates observed so far: each one's estimates, fitted once, and
/// `held[c][y]` for every pair. Candidates of a later round are fitted and scored against the
/// earlier ones' processings (and these against theirs); nothing is fitted or scored twice.
pub(super) struct Scores {
    /// The held-back spans; none: scored on the `[[validate]]` experiments.
    folds: Option<Folds>,
    /// Per candidate, the time of each row it is scored on.
    times: Vec<Vec<(usize, f64)>>,
    /// Per candidate, its estimate without each span (or on all the estimation rows).
    estimates: Vec<Vec<DVector<f64>>>,
    /// `held[c][y]`: candidate `c`'s relative error [%] on candidate `y`'s processing.
    pub held: Vec<Vec<f64>>,
    /// Threads for the fits and the scores, one candidate each at a time (the same result
    /// whatever the count).
    threads: usize,
}

impl Scores {
    /// The scores of `observed`: with `folds`, contiguous spans of the estimation experiments
    /// held back in turn (the spans and their guard from these candidates), else on the
    /// validation experiments.
    pub fn new(observed: &[Observed], folds: bool, threads: usize) -> Scores {
        let folds = folds.then(|| Folds::of(observed));
        let mut scores = Scores { folds, times: Vec::new(), estimates: Vec::new(), held: Vec::new(), threads };
        scores.extend(observed);
        scores
    }

    /// The candidates of `observed` beyond those scored (the same first ones) fitted, and
    /// every pair with one of them scored.
    pub fn extend(&mut self, observed: &[Observed]) {
        let (old, n) = (self.estimates.len(), observed.len());
        let fitted = crate::parallel::map_indexed(n - old, self.threads, |i| {
            let times = row_times(self.scored_on(&observed[old + i]));
            (self.fit(&observed[old + i], &times), times)
        });
        for (estimates, times) in fitted {
            self.estimates.push(estimates);
            self.times.push(times);
        }
        for row in &mut self.held {
            row.resize(n, f64::NAN);
        }
        self.held.resize(n, vec![f64::NAN; n]);
        // Per processing `y`, the candidates not yet scored on it.
        let by = |y: usize| -> Vec<usize> { if y < old { (old..n).collect() } else { (0..n).collect() } };
        let errors = crate::parallel::map_indexed(n, self.threads, |y| {
            let chis: Vec<&[DVector<f64>]> = by(y).iter().map(|&c| self.estimates[c].as_slice()).collect();
            let times = &self.times[y];
            match &self.folds {
                Some(folds) => errors_pct(&observed[y].obs, times, |r| folds.held(times[r]), &chis),
                None => errors_pct(self.scored_on(&observed[y]), times, |_| Some(0), &chis),
            }
        });
        for (y, errors) in errors.into_iter().enumerate() {
            for (c, e) in by(y).into_iter().zip(errors) {
                self.held[c][y] = e;
            }
        }
    }

    /// The rows a candidate's processing is scored on.
    fn scored_on<'o>(&self, o: &'o Observed) -> &'o Observation {
        if self.folds.is_some() { &o.obs } else { o.validation.as_ref().expect("validation rows") }
    }

    /// A candidate's estimates: without each held-back span, or on all the estimation rows.
    fn fit(&self, o: &Observed, times: &[(usize, f64)]) -> Vec<DVector<f64>> {
        let (g, h) = gram(&o.obs, |_| true);
        match &self.folds {
            Some(folds) => (0..FOLDS)
                .map(|k| {
                    let (gk, hk) = gram(&o.obs, |r| folds.excluded(k, times[r]));
                    solve_normal(&(&g - gk), &(&h - hk))
                })
                .collect(),
            None => vec![solve_normal(&g, &h)],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Normal equations of `w` (rows x columns, row-major) and `y`.
    fn normal(w: &[Vec<f64>], y: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
        let a = DMatrix::from_fn(w.len(), w[0].len(), |i, j| w[i][j]);
        let b = DVector::from_column_slice(y);
        (a.transpose() * &a, a.transpose() * b)
    }

    /// Rows of a few sinusoids of different scales (columns from 1e-3 to 1e3).
    fn rows(n: usize, p: usize) -> Vec<Vec<f64>> {
        (0..n).map(|k| (0..p).map(|c| 10f64.powi(c as i32 % 7 - 3) * ((k as f64 + 0.5) * (0.37 + 0.11 * c as f64)).sin()).collect()).collect()
    }

    #[test]
    fn a_well_conditioned_fit_by_cholesky_is_the_svds_to_round_off() {
        let w = rows(200, 9);
        let truth: Vec<f64> = (0..9).map(|c| (c as f64 - 4.0) / 10f64.powi(c as i32 % 7 - 3)).collect();
        let y: Vec<f64> = w.iter().map(|r| r.iter().zip(&truth).map(|(a, b)| a * b).sum()).collect();
        let (g, h) = normal(&w, &y);
        let x = solve_normal(&g, &h);
        for (a, b) in x.iter().zip(&truth) {
            assert!((a - b).abs() <= 1e-9 * b.abs().max(1e-3), "{a} against {b}");
        }
    }

    #[test]
    fn a_direction_the_rows_do_not_excite_is_left_at_zero_by_the_svd() {
        // Column 3 is column 1 twice: the fit is the minimum-norm one in the scaled columns,
        // not a Cholesky of a singular matrix.
        let mut w = rows(120, 5);
        for r in &mut w {
            r[3] = 2.0 * r[1];
        }
        let y: Vec<f64> = w.iter().map(|r| r[0] + r[1] + r[4]).collect();
        let (g, h) = normal(&w, &y);
        let x = solve_normal(&g, &h);
        assert!(x.iter().all(|v| v.is_finite()));
        // The prediction is exact, and the split between the twin columns is the SVD's.
        let pred: Vec<f64> = w.iter().map(|r| r.iter().zip(x.iter()).map(|(a, b)| a * b).sum()).collect();
        assert!(pred.iter().zip(&y).all(|(a, b)| (a - b).abs() < 1e-8 * b.abs().max(1.0)));
        let d: Vec<f64> = (0..5).map(|i| 1.0 / g[(i, i)].sqrt()).collect();
        let by_svd = solve_by_svd(DMatrix::from_fn(5, 5, |i, j| g[(i, j)] * d[i] * d[j]), &DVector::from_fn(5, |i, _| h[i] * d[i]));
        for i in 0..5 {
            assert!((x[i] - by_svd[i] * d[i]).abs() < 1e-12 * (1.0 + x[i].abs()));
        }
    }
}
