//! How a setting is judged: the identified parameters' torque error on the held-out
//! trajectory, on its noise-free reference states against the true robot's torque
//! (`||W_r (chi - chi*)|| / ||W_r chi*||`, the rows of every 10th sample), and the best of a
//! fine grid of hand settings by that error.

use idim::dynamics::Coulomb;
use idim::identification::{identify_experiments, DeadBand, IdentifyOptions, Log, Processing};
use idim::model::Model;
use idim::parameters::ParameterModel;
use idim::simulation::SimLog;

/// The held-out trajectory's reference rows and the true torque on them.
pub struct Truth {
    w: Vec<Vec<f64>>,
    tau: Vec<f64>,
}

impl Truth {
    pub fn new(plant: &Model, pm: &ParameterModel, val: &SimLog) -> Truth {
        let (n, np) = (plant.dof(), pm.len());
        let chi = pm.values_of(plant);
        let mut ws = pm.workspace(plant);
        let mut rows = vec![0.0; n * np];
        let (mut w, mut tau) = (Vec::new(), Vec::new());
        let at = |x: &Vec<Vec<f64>>, k: usize| x.iter().map(|c| c[k]).collect::<Vec<f64>>();
        for k in (0..val.t.len()).step_by(10) {
            pm.rows_into(plant, &mut ws, &at(&val.qr, k), &at(&val.qdr, k), &at(&val.qddr, k), Coulomb::Sign, &mut rows);
            for j in 0..n {
                let r = rows[j * np..(j + 1) * np].to_vec();
                tau.push(r.iter().zip(&chi).map(|(a, b)| a * b).sum());
                w.push(r);
            }
        }
        Truth { w, tau }
    }
    /// The relative torque error [%] of `values` on the held-out reference.
    pub fn error_pct(&self, values: &[f64]) -> f64 {
        let (mut e, mut y) = (0.0, 0.0);
        for (r, t) in self.w.iter().zip(&self.tau) {
            let p: f64 = r.iter().zip(values).map(|(a, b)| a * b).sum();
            e += (p - t) * (p - t);
            y += t * t;
        }
        100.0 * (e / y).sqrt()
    }
}

/// A hand setting: low-pass cut-off, decimation, hold-midpoint pairing, dead band (a share
/// of each joint's peak speed; 0 none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hand {
    pub cutoff: f64,
    pub decimate: usize,
    pub hold: bool,
    pub dead_band: f64,
}

impl Hand {
    pub fn processing(&self, base: &Processing, peaks: &[f64]) -> Processing {
        Processing {
            lowpass_cutoff: Some(self.cutoff),
            decimate: Some(self.decimate),
            hold_midpoint: self.hold,
            min_velocity: Some(DeadBand::PerJoint(peaks.iter().map(|p| self.dead_band * p).collect())),
            ..base.clone()
        }
    }
}

/// The 99.5th percentile of each joint's true speed.
pub fn peak_speeds(log: &SimLog) -> Vec<f64> {
    log.qd_true
        .iter()
        .map(|v| {
            let mut s: Vec<f64> = v.iter().map(|x| x.abs()).collect();
            s.sort_by(f64::total_cmp);
            s[s.len() * 995 / 1000]
        })
        .collect()
}

/// The error of one hand setting (NaN when idim refuses it).
pub fn hand_error(model: &Model, pm: &ParameterModel, logs: &[Log], base: &IdentifyOptions, peaks: &[f64], truth: &Truth, h: &Hand) -> f64 {
    let opts = IdentifyOptions { processing: h.processing(&base.processing, peaks), ..base.clone() };
    match identify_experiments(model, pm, logs, &opts) {
        Ok(id) => truth.error_pct(id.values()),
        Err(_) => f64::NAN,
    }
}

/// Geometric ladder from `lo` to `hi` by `ratio`.
fn ladder(lo: f64, hi: f64, ratio: f64) -> Vec<f64> {
    let mut v = Vec::new();
    let mut x = lo;
    while x <= hi * 1.0001 {
        v.push(x);
        x *= ratio;
    }
    v
}

/// The best hand setting by a search over a grid: cut-offs from 2x the motion band to
/// 0.4 fs and decimations down to a filter cut-off of 1.5x the band on doubling ladders,
/// refined by sqrt(2) around the three best, then the pairing and the dead band at the best.
/// `error` judges a setting (NaN: refused).
pub fn best_hand(error: impl Fn(&Hand) -> f64, band: f64, fs: f64, params: usize, samples: usize) -> (Hand, f64) {
    let mut tried: Vec<(Hand, f64)> = Vec::new();
    let eval = |h: Hand, tried: &mut Vec<(Hand, f64)>| {
        if !tried.iter().any(|(x, _)| x == &h) {
            let e = error(&h);
            tried.push((h, e));
        }
    };
    let max_r = ((0.4 * fs / (1.5 * band)).floor() as usize).min(samples / (3 * params).max(1)).max(1);
    let decims: Vec<usize> = ladder(1.0, max_r as f64, 2.0).iter().map(|r| r.round() as usize).collect();
    for &fc in &ladder(2.0 * band, 0.4 * fs, 2.0) {
        for &r in &decims {
            // A decimation filter far above the low-pass adds nothing a smaller factor lacks.
            if r == 1 || 0.4 * fs / r as f64 <= 2.0 * fc {
                eval(Hand { cutoff: fc, decimate: r, hold: true, dead_band: 0.02 }, &mut tried);
            }
        }
    }
    let ranked = |tried: &[(Hand, f64)]| {
        let mut v: Vec<(Hand, f64)> = tried.iter().filter(|(_, e)| e.is_finite()).cloned().collect();
        v.sort_by(|a, b| a.1.total_cmp(&b.1));
        v
    };
    let s = std::f64::consts::SQRT_2;
    for (h, _) in ranked(&tried).into_iter().take(3) {
        for fc in [h.cutoff / s, h.cutoff, h.cutoff * s] {
            for r in [(h.decimate as f64 / s).round() as usize, h.decimate, (h.decimate as f64 * s).round() as usize] {
                if r >= 1 && r <= max_r && fc < 0.45 * fs {
                    eval(Hand { cutoff: fc, decimate: r, ..h }, &mut tried);
                }
            }
        }
    }
    let best = ranked(&tried)[0].0;
    for db in [0.0, 0.01, 0.02, 0.05] {
        eval(Hand { dead_band: db, ..best }, &mut tried);
    }
    ranked(&tried)[0]
}
