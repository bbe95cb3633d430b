//! Channel alignment: the torque channel shifted against the positions by a given delay, or
//! by the delay that minimises the LS residual (`torque_delay = "auto"`).
//!
//! A delay moves `Y` only, so the scan keeps the triangular factor `R` of `W` and evaluates
//! the residual of each delay as `||y_d||^2 - ||R^-T W' y_d||^2` (the part of `y_d` outside
//! the span of `W`): a coarse grid over the bracket, then a golden-section refinement. The
//! residual is smooth in `d` (the decimated torque is band-limited), which a
//! cross-correlation would not exploit as directly: it weighs every joint by its torque, not
//! by what the model can explain.

use super::config::{Estimation, Processing, TorqueDelay};
use super::observation::Observation;
use crate::error::{Error, Result};
use crate::linalg::{rank_revealing_qr, stacked_factor, Pivoting, RowBlock};
use nalgebra::{DMatrix, DVector};

/// The delays tried and the relative error (%) of each, the one used, and how it was chosen.
#[derive(Debug, Clone, serde::Serialize)]
pub struct DelayScan {
    pub delay_s: f64,
    pub auto: bool,
    /// `(delay [s], relative error [%])`, in increasing delay.
    pub scan: Vec<(f64, f64)>,
    /// The bracket `[-b, b]` [s] the minimum was found inside (`torque_delay_max`, widened
    /// while the grid's minimum sat on its edge).
    pub bracket_s: f64,
    /// Why the bracket was widened, when it was.
    pub note: Option<String>,
}

/// `Y` of the whole observation for a delay `d` (rows outside the dead band zeroed).
fn y_for(obs: &Observation, n: usize, d: f64) -> DVector<f64> {
    let mut y = DVector::zeros(obs.y.len());
    for (e, x) in obs.experiments.iter().enumerate() {
        let s = x.sampler.as_ref().expect("a sampler for every experiment with a delay");
        for j in 0..n {
            let r = obs.rows_of(e, j);
            s.y(j, d, &mut y.as_mut_slice()[r]);
        }
    }
    for (v, u) in y.iter_mut().zip(&obs.used) {
        if !u {
            *v = 0.0;
        }
    }
    y
}

/// `Y` of a held observation delayed by `d` now (before it is stacked with factored ones,
/// whose `Y` is delayed as it is built).
pub fn delay_y(obs: &mut Observation, d: f64) {
    let n = obs.joint.iter().max().map_or(0, |j| j + 1);
    obs.y = y_for(obs, n, d);
}

/// The residual of every delay from the factor of `W` alone.
struct Residual<'a> {
    obs: &'a Observation,
    w: &'a DMatrix<f64>,
    n: usize,
    blocks: Vec<RowBlock>,
    cols: Vec<usize>,
    r: DMatrix<f64>,
}

impl<'a> Residual<'a> {
    fn new(obs: &'a Observation, w: &'a DMatrix<f64>, blocks: Vec<RowBlock>, est: &Estimation) -> Result<Residual<'a>> {
        let n = obs.joint.iter().max().map_or(0, |j| j + 1);
        let full = stacked_factor(w, None, &blocks);
        let split = rank_revealing_qr(&full, est.rank_tol, est.rank_tol, Pivoting::Priority);
        let mut cols = split.independent;
        cols.sort_unstable();
        if cols.is_empty() {
            return Err(Error::numerical("the trajectory excites no parameter: W is zero"));
        }
        let r = full.select_columns(&cols).qr().r();
        Ok(Residual { obs, w, n, blocks, cols, r })
    }

    /// The relative residual (%) of delay `d`.
    fn at(&self, d: f64) -> f64 {
        let y = y_for(self.obs, self.n, d);
        let p = self.w.ncols();
        let mut wty = vec![0.0; p];
        for b in &self.blocks {
            for &c in &b.cols {
                wty[c] += self.w.column(c).rows(b.rows.start, b.rows.len()).dot(&y.rows(b.rows.start, b.rows.len()));
            }
        }
        let rhs = DVector::from_iterator(self.cols.len(), self.cols.iter().map(|&c| wty[c]));
        let z = self.r.tr_solve_upper_triangular(&rhs).unwrap_or_else(|| DVector::zeros(self.cols.len()));
        let yy = y.norm_squared();
        if yy == 0.0 {
            return 0.0;
        }
        100.0 * ((yy - z.norm_squared()).max(0.0) / yy).sqrt()
    }
}

/// Apply the configured delay to `obs` (its `Y` replaced), scanning for it when `"auto"`. A
/// factored observation has its `Y` delayed as it was built (`"auto"` was refused there).
pub fn align(obs: &mut Observation, p: &Processing, est: &Estimation, shortest_log_s: f64) -> Result<Option<DelayScan>> {
    let Some(delay) = p.torque_delay else { return Ok(None) };
    let limit = 0.1 * shortest_log_s;
    let dt = obs.experiments.iter().filter_map(|x| x.sampler.as_ref().map(|s| s.dt())).fold(f64::INFINITY, f64::min);
    let scan = match delay {
        TorqueDelay::Seconds(d) => {
            if d.abs() > limit {
                return Err(Error::setting("processing.torque_delay", format!("{d} s is longer than a tenth of the shortest experiment ({shortest_log_s} s)")));
            }
            DelayScan { delay_s: d, auto: false, scan: Vec::new(), bracket_s: 0.0, note: None }
        }
        TorqueDelay::Auto(_) => {
            let max = p.torque_delay_max.min(limit);
            let Some(w) = obs.w.dense() else {
                return Err(Error::setting("processing.torque_delay", "\"auto\" needs the observation matrix W in memory (processing.observation_memory_mib)"));
            };
            let res = Residual::new(obs, w, obs.row_blocks(), est)?;
            let (mut scan, mut bracket) = (Vec::new(), max);
            let best = loop {
                let step = (bracket / 10.0).max(dt);
                let grid = grid_scan(&res, bracket, step, &mut scan);
                // A minimum on the bracket's edge is the bracket's answer, not the data's:
                // widen (doubling, up to a tenth of the shortest experiment) until it is inside.
                if grid.interior {
                    break (grid.best, step);
                }
                if bracket >= limit {
                    return Err(Error::setting(
                        "processing.torque_delay",
                        format!("\"auto\": the residual is smallest at the bracket's edge ({:+.6} s) even widened to a tenth of the shortest experiment (+-{limit:.6} s): the delay is not found inside what the data can tell; give it in seconds, or check that the torque and position channels belong together", grid.best),
                    ));
                }
                bracket = (2.0 * bracket).min(limit);
            };
            let note = (bracket > max).then(|| format!("processing.torque_delay = \"auto\": the residual's minimum sat on the edge of torque_delay_max = {max} s; the bracket was widened to +-{bracket:.6} s, where the minimum is inside"));
            let (delay, _) = golden_section(|d| res.at(d), best.0 - best.1, best.0 + best.1, dt / 10.0, &mut scan);
            scan.sort_by(|a, b| a.0.total_cmp(&b.0));
            scan.dedup_by(|a, b| a.0 == b.0);
            DelayScan { delay_s: delay, auto: true, scan, bracket_s: bracket, note }
        }
    };
    if obs.w.dense().is_some() {
        delay_y(obs, scan.delay_s);
    }
    Ok(Some(scan))
}

/// The grid's smallest residual and whether it lies inside the bracket.
struct Grid {
    best: f64,
    interior: bool,
}

/// The residual on the grid `-bracket, -bracket + step, .., bracket`, recorded in `seen`.
fn grid_scan(res: &Residual, bracket: f64, step: f64, seen: &mut Vec<(f64, f64)>) -> Grid {
    let k = (bracket / step + 1e-9).floor() as i64;
    let grid: Vec<(f64, f64)> = (-k..=k).map(|i| i as f64 * step).map(|d| (d, res.at(d))).collect();
    let i = (0..grid.len()).fold(0, |a, b| if grid[b].1 < grid[a].1 { b } else { a });
    seen.extend_from_slice(&grid);
    Grid { best: grid[i].0, interior: i > 0 && i + 1 < grid.len() }
}

/// The minimum of a unimodal `f` on `[a, b]` to `tol`, every evaluation recorded.
fn golden_section(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, tol: f64, seen: &mut Vec<(f64, f64)>) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    seen.extend([(c, fc), (d, fd)]);
    while b - a > tol {
        if fc < fd {
            b = d;
            (d, fd) = (c, fc);
            c = b - g * (b - a);
            fc = f(c);
            seen.push((c, fc));
        } else {
            a = c;
            (c, fc) = (d, fd);
            d = a + g * (b - a);
            fd = f(d);
            seen.push((d, fd));
        }
    }
    if fc < fd { (c, fc) } else { (d, fd) }
}
