//! The online identifier: samples pushed at the control rate into a preallocated window;
//! a window solve filters, down-samples and solves the LS (eq. 24) with standard deviations.

use crate::base::{rank_revealing_qr, Pivoting};
use crate::error::{Error, Result};
use crate::identification::{solve, ParameterModel, SigmaEstimate};
use crate::signal::{butter, filtfilt_many, Padding, TransferFunction};
use nalgebra::{DMatrix, DVector};

/// The LS solution of one window.
#[derive(Debug, Clone)]
pub struct WindowSolution {
    pub values: Vec<f64>,
    pub std_pct: Vec<Option<f64>>,
    pub excited: Vec<bool>,
    /// `||Y - W chi|| / ||Y||` on the filtered rows.
    pub torque_error_rel: f64,
}

pub struct Identifier {
    n: usize,
    p: usize,
    structure: Vec<usize>,
    window: usize,
    /// Samples kept before the window (capacity = window + margin), filtered with it and then
    /// discarded, so that the window's first rows carry no edge transient of the filter.
    margin: usize,
    keep: usize,
    tf: TransferFunction,
    /// Ring buffers: `y[s * n + j]`, `w[s * n * p + e]`.
    y: Vec<f64>,
    w: Vec<f64>,
    head: usize,
    count: usize,
}

impl Identifier {
    /// A window of `window` samples at period `dt`, low-pass `lowpass` Hz, one sample kept
    /// every `keep` samples.
    pub fn new(pm: &ParameterModel, n: usize, window: usize, dt: f64, lowpass: f64, keep: usize) -> Result<Identifier> {
        let p = pm.len();
        let wn = 2.0 * lowpass * dt;
        if !(wn > 0.0 && wn < 1.0) {
            return Err(Error::setting("ilic.lowpass", format!("{lowpass} Hz must be below the Nyquist frequency {}", 0.5 / dt)));
        }
        if keep == 0 || window < 4 * keep || window / keep <= p {
            return Err(Error::setting("ilic.t_obs", format!("a window of {window} samples keeps too few rows for {p} parameters")));
        }
        // Five time constants of the low-pass (2.5 / f_c s): its edge transient has died out.
        let margin = (2.5 / lowpass / dt).round() as usize;
        let cap = window + margin;
        Ok(Identifier {
            n,
            p,
            structure: pm.structure.clone(),
            window,
            margin,
            keep,
            tf: butter(4, wn)?,
            y: vec![0.0; cap * n],
            w: vec![0.0; cap * n * p],
            head: 0,
            count: 0,
        })
    }

    /// Record one sample: applied torques `y` (n) and regressor rows (n x p, row-major).
    /// Allocates nothing.
    pub fn push(&mut self, y: &[f64], rows: &[f64]) {
        let (n, np) = (self.n, self.n * self.p);
        self.y[self.head * n..(self.head + 1) * n].copy_from_slice(y);
        self.w[self.head * np..(self.head + 1) * np].copy_from_slice(rows);
        let cap = self.window + self.margin;
        self.head = (self.head + 1) % cap;
        self.count = (self.count + 1).min(cap);
    }

    /// A whole window has been recorded.
    pub fn is_full(&self) -> bool {
        self.count >= self.window
    }

    /// Solve on the current window. Cost: one zero-phase filter per structurally non-zero
    /// (joint, column) series and per joint torque over the window, then a QR of
    /// `n window / keep` rows: bounded by the window size, independent of the run length.
    pub fn solve(&self) -> Result<WindowSolution> {
        let (n, p, m) = (self.n, self.p, self.count);
        let cap = self.window + self.margin;
        let order = |s: usize| (self.head + cap - m + s) % cap;
        let mut series: Vec<Vec<f64>> = Vec::with_capacity(n + self.structure.len());
        for j in 0..n {
            series.push((0..m).map(|s| self.y[order(s) * n + j]).collect());
        }
        for &e in &self.structure {
            series.push((0..m).map(|s| self.w[order(s) * n * p + e]).collect());
        }
        let refs: Vec<&[f64]> = series.iter().map(|v| v.as_slice()).collect();
        let filtered = filtfilt_many(&self.tf, &refs, Padding::Matlab)?;
        // Rows of the window only (the margin before it only settles the filter).
        let first = m.saturating_sub(self.window);
        let kept: Vec<usize> = (first + self.keep / 2..m).step_by(self.keep).collect();
        let rows = kept.len();
        let mut w = DMatrix::zeros(n * rows, p);
        let mut y = DVector::zeros(n * rows);
        for j in 0..n {
            for (r, &s) in kept.iter().enumerate() {
                y[j * rows + r] = filtered[j][s];
            }
        }
        for (si, &e) in self.structure.iter().enumerate() {
            let (j, c) = (e / p, e % p);
            for (r, &s) in kept.iter().enumerate() {
                w[(j * rows + r, c)] = filtered[n + si][s];
            }
        }
        // Excitation is judged on the window's own, unfiltered rows: the filter carries some of
        // the margin's motion into the window, and on noise-free data %sigma alone would then
        // accept estimates from a window with no excitation (a hold).
        let mut raw = DMatrix::zeros(n * rows, p);
        for &e in &self.structure {
            let (j, c) = (e / p, e % p);
            for (r, &s) in kept.iter().enumerate() {
                raw[(j * rows + r, c)] = self.w[order(s) * n * p + e];
            }
        }
        let raw_split = rank_revealing_qr(&raw, 1e-6, 1e-6, Pivoting::Priority);
        if raw_split.independent.is_empty() {
            return Err(Error::numerical("the window excites no parameter (the reference is at rest or constant)"));
        }
        let mut sol = solve(&w, &y, SigmaEstimate::Unbiased, 1e-6)?;
        for c in raw_split.dependent {
            sol.excited[c] = false;
        }
        let std_pct = (0..p).map(|i| sol.std_pct(i)).collect();
        let res: f64 = sol.residual.iter().map(|e| e * e).sum::<f64>().sqrt();
        Ok(WindowSolution { values: sol.values, std_pct, excited: sol.excited, torque_error_rel: res / y.norm() })
    }
}
