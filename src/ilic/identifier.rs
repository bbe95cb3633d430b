//! The online identifier: samples pushed at the control rate into a preallocated window;
//! a window solve reads the zero-phase low-passed rows at the kept samples and solves the LS
//! (eq. 24) by QR with standard deviations.
//!
//! The two halves can live on two threads: [`Identifier`] records on the control thread and
//! freezes each window into a [`FrozenWindow`] (its end at once, its blocks one a sample);
//! a [`WindowSolver`] solves the frozen window wherever it is sent.

use crate::linalg::{rank_revealing_qr, stacked_factor, Pivoting, RowBlock};
use crate::error::{Error, Result};
use crate::identification::{solve_reduced, Estimation};
use crate::parameters::{Entry, ParameterModel, RowsView};
use crate::signal::{butter_sos, FrozenStream, StreamReader, StreamingFiltfilt};
use nalgebra::{DMatrix, DVector};

/// The LS solution of one window.
#[derive(Debug, Clone)]
pub struct WindowSolution {
    pub values: Vec<f64>,
    pub std_pct: Vec<Option<f64>>,
    pub excited: Vec<bool>,
    /// `||Y - W chi|| / ||Y||` on the filtered rows.
    pub torque_error_rel: f64,
    /// The triangular factor of the window's `[W | Y]` (`(p + 1) x (p + 1)`): the residual of
    /// any `chi` on this window is `||R [chi; -1]||`.
    pub factor: DMatrix<f64>,
}

pub struct Identifier {
    n: usize,
    structure: Vec<Entry>,
    window: usize,
    keep: usize,
    /// Y (n series) and every structurally non-zero entry of W, low-passed zero-phase: the
    /// forward pass runs here, sample by sample; the backward pass only at the kept samples
    /// when a window is solved.
    filter: StreamingFiltfilt,
    x: Vec<f64>,
    /// Unfiltered structural entries at the kept samples (ring by kept index), for the
    /// excitation check.
    raw: Vec<f64>,
    raw_cap: usize,
    ended: bool,
    solver: WindowSolver,
}

/// The solving half: what a window solve needs besides the window (the filter's backward
/// pass, the structure of `W`, the estimation options). `Send`: it may run on a worker thread.
#[derive(Clone)]
pub struct WindowSolver {
    n: usize,
    p: usize,
    structure: Vec<Entry>,
    keep: usize,
    raw_cap: usize,
    estimation: Estimation,
    reader: StreamReader,
}

/// One window, frozen for its solve: the filter's end and the window's kept blocks, and the
/// unfiltered entries at its kept samples (both rings by kept index, as in the identifier).
#[derive(Clone)]
pub struct FrozenWindow {
    stream: FrozenStream,
    raw: Vec<f64>,
}

impl FrozenWindow {
    /// Every block of the window has been copied.
    pub fn is_complete(&self) -> bool {
        self.stream.is_complete()
    }
    /// The number of samples recorded when the window ended.
    pub fn end(&self) -> usize {
        self.stream.end()
    }
}

impl Identifier {
    /// A window of `window` samples at period `dt`, low-pass `lowpass` Hz (Butterworth 4,
    /// zero-phase), one sample kept every `keep` samples, solved per `estimation`.
    pub fn new(pm: &ParameterModel, n: usize, window: usize, dt: f64, lowpass: f64, keep: usize, estimation: Estimation) -> Result<Identifier> {
        let p = pm.len();
        let wn = 2.0 * lowpass * dt;
        if !(wn > 0.0 && wn < 1.0) {
            return Err(Error::setting("ilic.lowpass", format!("{lowpass} Hz must be below the Nyquist frequency {}", 0.5 / dt)));
        }
        if keep == 0 || window < 4 * keep || window / keep <= p {
            return Err(Error::setting("ilic.t_obs", format!("a window of {window} samples keeps too few rows for {p} parameters")));
        }
        let series = n + pm.structure.len();
        let raw_cap = window / keep + 8;
        let filter = StreamingFiltfilt::new(&butter_sos(4, wn)?, series, keep, keep / 2, window)?;
        let solver = WindowSolver { n, p, structure: pm.structure.clone(), keep, raw_cap, estimation, reader: filter.reader() };
        Ok(Identifier {
            n,
            structure: pm.structure.clone(),
            window,
            keep,
            filter,
            x: vec![0.0; series],
            raw: vec![0.0; raw_cap * pm.structure.len()],
            raw_cap,
            ended: false,
            solver,
        })
    }

    /// Record one sample: applied torques `y` (n) and regressor rows (n x p, row-major).
    /// Allocates nothing; costs the forward pass of the low-pass on every series.
    pub fn push(&mut self, y: &[f64], rows: &[f64]) {
        let n = self.n;
        self.x[..n].copy_from_slice(y);
        let view = RowsView::new(rows, self.solver.p);
        for (x, &e) in self.x[n..].iter_mut().zip(&self.structure) {
            *x = view.get(e);
        }
        self.push_x();
    }

    /// [`push`](Self::push) with the rows given by their structural entries (in the order of
    /// the parameter model's `structure`), as the ILIC controller's hold builds them.
    pub fn push_entries(&mut self, y: &[f64], entries: &[f64]) {
        let n = self.n;
        assert!(y.len() == n && entries.len() == self.structure.len(), "Identifier::push_entries: {} torques and {} entries for {n} joints and {} entries", y.len(), entries.len(), self.structure.len());
        self.x[..n].copy_from_slice(y);
        self.x[n..].copy_from_slice(entries);
        self.push_x();
    }

    /// The sample in `x` into the filter (and the raw ring at a kept sample).
    fn push_x(&mut self) {
        let t = self.filter.len();
        if self.filter.is_kept(t) {
            let slot = ((t - self.keep / 2) / self.keep) % self.raw_cap;
            let m = self.structure.len();
            self.raw[slot * m..(slot + 1) * m].copy_from_slice(&self.x[self.n..]);
        }
        self.filter.push(&self.x);
    }

    /// A whole window has been recorded.
    pub fn is_full(&self) -> bool {
        self.filter.len() >= self.window
    }

    /// The window ends here (for [`solve`](Self::solve), which solves it at once).
    pub fn end_window(&mut self) {
        self.ended = true;
    }

    /// Kept blocks in a window (what a frozen window copies).
    pub fn blocks_per_window(&self) -> usize {
        self.window.div_ceil(self.keep) + 1
    }

    /// The solving half (a clone: it may be sent to another thread).
    pub fn solver(&self) -> WindowSolver {
        self.solver.clone()
    }

    /// Room for one frozen window (allocates; [`freeze`](Self::freeze) reuses it).
    pub fn frozen_window(&self) -> FrozenWindow {
        FrozenWindow { stream: self.filter.frozen(self.window), raw: vec![0.0; self.raw.len()] }
    }

    /// Freeze the window ending now into `f`: the filter's end at once (about 20 numbers a
    /// series); its blocks follow with [`copy_blocks`](Self::copy_blocks). Allocates nothing.
    pub fn freeze(&self, f: &mut FrozenWindow) {
        self.filter.freeze(&mut f.stream);
    }

    /// Copy up to `max` more blocks of the frozen window (and their unfiltered entries); true
    /// when it is complete. One a sample keeps pace with the stream. Allocates nothing.
    pub fn copy_blocks(&self, f: &mut FrozenWindow, max: usize) -> bool {
        let from = f.stream.next_block();
        let done = self.filter.copy_blocks(&mut f.stream, max);
        let m = self.structure.len();
        for r in from..f.stream.next_block() {
            let slot = r % self.raw_cap;
            f.raw[slot * m..(slot + 1) * m].copy_from_slice(&self.raw[slot * m..(slot + 1) * m]);
        }
        done
    }

    /// Solve the window as it is now, once [`end_window`](Self::end_window) has marked its end
    /// (freezes a copy, then [`WindowSolver::solve`]; allocates).
    pub fn solve(&self) -> Result<WindowSolution> {
        if !self.ended {
            return Err(Error::numerical("no window has ended yet (end_window comes before solve)"));
        }
        let mut f = self.frozen_window();
        self.freeze(&mut f);
        self.copy_blocks(&mut f, usize::MAX);
        self.solver.solve(&f)
    }
}

impl WindowSolver {
    /// Solve a frozen window.
    ///
    /// Cost, bounded by the window size and independent of the run length: the backward pass
    /// at the `R = window / keep` kept samples (`R` products of a 4 x 4 matrix per series),
    /// then a QR of each joint's `R` rows on its non-zero columns and one of the stacked
    /// triangles, plus an excitation check on `R / 2` unfiltered rows. It allocates (about
    /// `3 n R p` numbers); `cargo bench --bench ilic` times it.
    pub fn solve(&self, f: &FrozenWindow) -> Result<WindowSolution> {
        let (n, p) = (self.n, self.p);
        let (mut times, mut vals) = (Vec::new(), Vec::new());
        self.reader.read_frozen(&f.stream, &mut times, &mut vals)?;
        let rows = times.len();
        let series = n + self.structure.len();
        let mut w = DMatrix::zeros(n * rows, p);
        let mut y = DVector::zeros(n * rows);
        // Unfiltered rows, every other kept sample: enough to decide what the window excites.
        let raw_rows: Vec<usize> = (0..rows).step_by(2).collect();
        let mut raw = DMatrix::zeros(n * raw_rows.len(), p);
        for (si, &e) in self.structure.iter().enumerate() {
            let (j, c) = (e.row, e.col);
            let mut col = w.column_mut(c);
            for r in 0..rows {
                col[j * rows + r] = vals[r * series + n + si];
            }
            let mut col = raw.column_mut(c);
            for (q, &r) in raw_rows.iter().enumerate() {
                let slot = ((times[r] - self.keep / 2) / self.keep) % self.raw_cap;
                col[j * raw_rows.len() + q] = f.raw[slot * self.structure.len() + si];
            }
        }
        for j in 0..n {
            for r in 0..rows {
                y[j * rows + r] = vals[r * series + j];
            }
        }
        // Excitation is judged on the window's own, unfiltered rows: the filter carries some of
        // the motion before the window into it, and on noise-free data %sigma alone would then
        // accept estimates from a window with no excitation (a hold).
        let raw_r = stacked_factor(&raw, None, &self.blocks(raw_rows.len()));
        let tol = self.estimation.rank_tol;
        let raw_split = rank_revealing_qr(&raw_r.columns(0, p).into_owned(), tol, tol, Pivoting::Priority);
        if raw_split.independent.is_empty() {
            return Err(Error::numerical("the window excites no parameter (the reference is at rest or constant)"));
        }
        let r_aug = stacked_factor(&w, Some(&y), &self.blocks(rows));
        let mut sol = solve_reduced(&r_aug, &w, &y, self.estimation.sigma, tol)?;
        for c in raw_split.dependent {
            sol.excited[c] = false;
        }
        let std_pct = (0..p).map(|i| sol.std_pct(i)).collect();
        let res: f64 = sol.residual.iter().map(|e| e * e).sum::<f64>().sqrt();
        Ok(WindowSolution { values: sol.values, std_pct, excited: sol.excited, torque_error_rel: res / y.norm(), factor: r_aug })
    }

    /// Each joint's rows (`rows` per joint) on its structurally non-zero columns.
    fn blocks(&self, rows: usize) -> Vec<RowBlock> {
        (0..self.n).map(|j| RowBlock { rows: j * rows..(j + 1) * rows, cols: self.structure.iter().filter(|e| e.row == j).map(|e| e.col).collect() }).collect()
    }
}
