//! The sampled and filtered system `Y = W chi + rho` (paper eq. 5-6): derivatives from the
//! positions, observation rows at every kept sample, then parallel decimation of `Y` and of
//! every column of `W` (section III, after eq. 10).

use super::config::{Processing, TorqueDelay};
use super::settle::{settle_with, Settled};
use super::log::Log;
use super::states::{JointStates, States};
use super::factored::{BlockAccumulator, FactoredBlock, ObservationMatrix};
use crate::linalg::RowBlock;
use crate::dynamics::{self, Coulomb};
use crate::parameters::{ParameterModel, RowsView};
use crate::error::{Error, Result};
use crate::model::Model;
use nalgebra::{DMatrix, DVector};

/// The sampled, filtered system `Y = W chi` of one or several experiments stacked: each
/// experiment a block of rows grouped by joint (joint 0's samples first).
#[derive(Debug, Clone)]
pub struct Observation {
    pub w: ObservationMatrix,
    pub y: DVector<f64>,
    /// Per joint, the columns its rows can be non-zero in (its structural entries).
    pub cols: Vec<Vec<usize>>,
    /// Joint of each row.
    pub joint: Vec<usize>,
    /// Whether each row enters the least squares (false: inside the velocity dead band
    /// `processing.min_velocity`; such rows are zero in `w` and `y`).
    pub used: Vec<bool>,
    /// The experiments, in row order.
    pub experiments: Vec<ExperimentRows>,
}

/// Where an experiment's rows are, and how they were processed.
#[derive(Debug, Clone)]
pub struct ExperimentRows {
    pub name: String,
    /// Time of each decimated sample (the same for every joint).
    pub t: Vec<f64>,
    /// Its first row.
    pub start: usize,
    /// The processing settings used, and why.
    pub settled: Settled,
    /// The filtered torque at the full rate, for shifting `Y` against `W` (torque delay).
    pub sampler: Option<TorqueSampler>,
    /// What may bias this experiment's result.
    pub warnings: Vec<String>,
    /// The time stamps as logged, when the log was resampled.
    pub jitter: Option<crate::signal::Jitter>,
}

/// `Y` of one experiment as a function of a torque delay `d`: the torque filtered zero-phase
/// by the decimation filter at the full rate, sampled at `t_k + d` (cubic interpolation of a
/// band-limited signal), minus the known parameters' decimated torque. The filter is linear
/// and time-invariant, so this is the decimated torque of the shifted log.
#[derive(Debug, Clone)]
pub struct TorqueSampler {
    /// Per joint, over the kept range at period `dt`.
    filtered: Vec<Vec<f64>>,
    known: Vec<Vec<f64>>,
    dt: f64,
    /// The decimated samples' times from the first kept sample [s].
    at: Vec<f64>,
}

impl TorqueSampler {
    fn new(tau: &[Vec<f64>], known: &[Vec<f64>], range: &std::ops::Range<usize>, st: &Settled, p: &Processing) -> Result<TorqueSampler> {
        let r = st.decimate;
        let (start, nout) = crate::signal::decimate_len(range.len(), r, p.decimate_offset);
        let filter = |x: &[f64]| -> Result<Vec<f64>> { if r > 1 { Ok(crate::signal::decimation_filtfilt(&[x], r, p.padding)?.remove(0)) } else { Ok(x.to_vec()) } };
        // Filtered over the kept range, as W is (parallel filtering, edges included); a shift
        // past the range's ends holds its end values.
        let filtered = tau.iter().map(|t| filter(&t[range.clone()])).collect::<Result<Vec<_>>>()?;
        let known = known.iter().map(|k| filter(k).map(|f| (0..nout).map(|i| f[start + i * r]).collect())).collect::<Result<Vec<_>>>()?;
        Ok(TorqueSampler { filtered, known, dt: st.dt, at: (0..nout).map(|i| (start + i * r) as f64 * st.dt).collect() })
    }

    /// The full-rate sample period [s].
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// `Y` of joint `j` for a delay `d` (the torque lags the positions by `d`).
    pub fn y(&self, j: usize, d: f64, out: &mut [f64]) {
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.torque_at(j, d, k) - self.known.get(j).map_or(0.0, |x| x[k]);
        }
    }
    /// The filtered torque of joint `j` at decimated sample `k` delayed by `d` (the known
    /// parameters' not taken off).
    fn torque_at(&self, j: usize, d: f64, k: usize) -> f64 {
        crate::signal::uniform_cubic_at(&self.filtered[j], self.dt, self.at[k] + d)
    }
}

impl Observation {
    /// Rows of joint `j` in experiment `e`.
    pub fn rows_of(&self, e: usize, j: usize) -> std::ops::Range<usize> {
        let x = &self.experiments[e];
        let m = x.t.len();
        x.start + j * m..x.start + (j + 1) * m
    }
    /// Rows of experiment `e`.
    pub fn experiment_rows(&self, e: usize) -> std::ops::Range<usize> {
        let x = &self.experiments[e];
        let n = self.joint.iter().max().map_or(0, |j| j + 1);
        x.start..x.start + n * x.t.len()
    }
    /// Rows of joint `j` in every experiment.
    pub fn joint_rows(&self, j: usize) -> impl Iterator<Item = usize> + '_ {
        (0..self.experiments.len()).flat_map(move |e| self.rows_of(e, j))
    }
    /// Rows that enter the least squares.
    pub fn used_rows(&self) -> usize {
        self.used.iter().filter(|u| **u).count()
    }

    /// The blocks of rows: each joint of each experiment on the joint's structurally
    /// non-zero columns.
    pub fn row_blocks(&self) -> Vec<RowBlock> {
        let n = self.cols.len();
        (0..self.experiments.len()).flat_map(|e| (0..n).map(move |j| (e, j))).map(|(e, j)| RowBlock { rows: self.rows_of(e, j), cols: self.cols[j].clone() }).collect()
    }

    /// The blocks' factors (of a factored observation, or of the rows of a dense one).
    pub fn factored_blocks(&self) -> Vec<FactoredBlock> {
        match &self.w {
            ObservationMatrix::Factored { blocks, .. } => blocks.clone(),
            ObservationMatrix::Dense(w) => self.row_blocks().iter().map(|b| FactoredBlock::of_rows(w, &self.y, b, &self.used)).collect(),
        }
    }

    /// Several experiments' systems one below the other: `W` whole when every one holds it,
    /// else factored (then a held part's `Y` must carry its torque delay already, as a
    /// factored part's does: `identify` sees to it).
    pub fn stack(parts: Vec<Observation>) -> Observation {
        let all_dense = parts.iter().all(|o| o.w.dense().is_some());
        let mut parts = parts.into_iter();
        let Some(mut out) = parts.next() else { panic!("stack needs at least one observation") };
        if !all_dense {
            out.w = ObservationMatrix::Factored { cols: out.w.ncols(), blocks: out.factored_blocks() };
        }
        for o in parts {
            let base = out.y.len();
            let p = out.w.ncols();
            out.w = match (out.w, &o.w) {
                (ObservationMatrix::Dense(a), ObservationMatrix::Dense(b)) => {
                    let mut w = DMatrix::zeros(base + o.y.len(), p);
                    w.rows_mut(0, base).copy_from(&a);
                    w.rows_mut(base, o.y.len()).copy_from(b);
                    ObservationMatrix::Dense(w)
                }
                (ObservationMatrix::Factored { cols, mut blocks }, _) => {
                    blocks.extend(o.factored_blocks().into_iter().map(|b| FactoredBlock { rows: b.rows.start + base..b.rows.end + base, ..b }));
                    ObservationMatrix::Factored { cols, blocks }
                }
                (ObservationMatrix::Dense(_), ObservationMatrix::Factored { .. }) => unreachable!("made factored above"),
            };
            out.y = out.y.iter().chain(o.y.iter()).copied().collect::<Vec<_>>().into();
            out.joint.extend(o.joint);
            out.used.extend(o.used);
            out.experiments.extend(o.experiments.into_iter().map(|x| ExperimentRows { start: x.start + base, ..x }));
        }
        out
    }
}

/// The structurally non-zero entries of the observation rows over the samples of `states`:
/// series `s` (samples `s m..(s + 1) m` of one buffer, `m` the samples in the range) is entry
/// `pm.structure[s]` over time; then, with known parameters, their torque per joint. The
/// samples are shared among `threads` threads in contiguous parts.
///
/// One buffer, zeroed by the allocator (fresh pages from the system): a vector per series
/// cloned from a zeroed one cost a copy of every byte on top (a sixth of a 6-joint IDIM-LS).
fn observation_series(model: &Model, pm: &ParameterModel, states: &States, threads: usize) -> (Vec<f64>, Vec<Vec<f64>>) {
    observation_series_in(model, pm, states, threads, states.range.len(), &mut Vec::new())
}

/// [`observation_series`] into a buffer of `spare` large enough to hold them (every entry is
/// written), else into fresh memory with room for `samples` samples (the other low-passes'
/// ranges of the same log, whose transients differ, then fit in it: the room beyond is never
/// touched, so never mapped): a buffer another low-pass let go has its pages mapped already,
/// where fresh ones cost the kernel's zeroing (a fifth of a selection's CPU time on the real TX40
/// log; NOTES.md, "Recycled series, and fewer candidates measured").
fn observation_series_in(model: &Model, pm: &ParameterModel, states: &States, threads: usize, samples: usize, spare: &mut Vec<Vec<f64>>) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = model.dof();
    let m = states.range.len();
    let need = m * pm.structure.len();
    let mut series = match spare.iter().position(|b| b.capacity() >= need) {
        Some(i) => spare.swap_remove(i),
        None => crate::parallel::large_zeroed(samples.max(m) * pm.structure.len()),
    };
    series.resize(need, 0.0);
    let mut known = if pm.known().is_empty() { Vec::new() } else { vec![vec![0.0; m]; n] };
    {
        let mut s: Vec<&mut [f64]> = series.chunks_mut(m.max(1)).collect();
        let mut k: Vec<&mut [f64]> = known.iter_mut().map(|x| x.as_mut_slice()).collect();
        series_into(model, pm, states, threads, &mut s, &mut k);
    }
    (series, known)
}

/// The full-rate series of every structural entry of `W` (entry `s` of `pm.structure` at
/// `s m..(s + 1) m`) at the states `q, qd, qdd` (per joint, `m` samples each), built as the
/// observation's are: a simulated robot's (IDIM-IV's instruments, DIDIM's regressor).
pub(crate) fn structural_series(model: &Model, pm: &ParameterModel, q: &[Vec<f64>], qd: &[Vec<f64>], qdd: &[Vec<f64>], threads: usize) -> Vec<f64> {
    let states = States { q, qd, qdd, range: 0..q.first().map_or(0, |x| x.len()) };
    observation_series(model, pm, &states, threads).0
}

/// [`observation_series`] into the caller's slices: `series[s]` (every structural entry) and,
/// with known parameters, `known[j]`, each as long as the range (every sample written).
fn series_into(model: &Model, pm: &ParameterModel, states: &States, threads: usize, series: &mut [&mut [f64]], known: &mut [&mut [f64]]) {
    let m = states.range.len();
    if m == 0 {
        return;
    }
    let threads = crate::parallel::thread_count(threads, m.div_ceil(SERIES_BLOCK));
    let part = m.div_ceil(threads).div_ceil(SERIES_BLOCK) * SERIES_BLOCK;
    let mut parts: Vec<(Vec<&mut [f64]>, Vec<&mut [f64]>)> = (0..m.div_ceil(part)).map(|_| (Vec::new(), Vec::new())).collect();
    for x in series.iter_mut() {
        for (t, c) in x.chunks_mut(part).enumerate() {
            parts[t].0.push(c);
        }
    }
    for x in known.iter_mut() {
        for (t, c) in x.chunks_mut(part).enumerate() {
            parts[t].1.push(c);
        }
    }
    if parts.len() == 1 {
        let (s, k) = &mut parts[0];
        series_part(model, pm, states, 0, s, k);
    } else {
        std::thread::scope(|scope| {
            for (t, (s, k)) in parts.iter_mut().enumerate() {
                scope.spawn(move || series_part(model, pm, states, t * part, s, k));
            }
        });
    }
}

/// Samples per block of rows: computed, then copied series by series (a cache-friendly
/// transpose).
const SERIES_BLOCK: usize = 256;

/// [`observation_series`] over the samples `start..start + series[0].len()` of the range.
/// The standard regressors of a block's samples come from the lane batch
/// ([`dynamics::regressor_batch`], several samples per vector register), on this thread.
fn series_part(model: &Model, pm: &ParameterModel, states: &States, start: usize, series: &mut [&mut [f64]], known: &mut [&mut [f64]]) {
    let (n, np, ns) = (model.dof(), pm.len(), model.n_std());
    let Some(m) = series.first().map(|x| x.len()).or_else(|| known.first().map(|x| x.len())) else { return };
    let mut block = vec![0.0; SERIES_BLOCK * n * np];
    // Standard regressors of up to 1 MiB at a time (all 256 samples for six joints).
    let sub = ((1usize << 17) / (n * ns).max(1)).clamp(8, SERIES_BLOCK) / 8 * 8;
    let mut standard = vec![0.0; sub * n * ns];
    let (mut qs, mut qds, mut qdds) = (vec![0.0; sub * n], vec![0.0; sub * n], vec![0.0; sub * n]);
    let mut known_at = vec![0.0; n];
    for b0 in (0..m).step_by(SERIES_BLOCK) {
        let len = SERIES_BLOCK.min(m - b0);
        for s0 in (0..len).step_by(sub) {
            let count = sub.min(len - s0);
            for s in 0..count {
                let k = states.range.start + start + b0 + s0 + s;
                for j in 0..n {
                    qs[s * n + j] = states.q[j][k];
                    qds[s * n + j] = states.qd[j][k];
                    qdds[s * n + j] = states.qdd[j][k];
                }
            }
            let r = 0..count * n;
            dynamics::regressor_batch(model, &qs[r.clone()], &qds[r.clone()], &qdds[r], Coulomb::Sign, &mut standard[..count * n * ns], 1);
            for s in 0..count {
                let (w, qd) = (&standard[s * n * ns..(s + 1) * n * ns], &qds[s * n..(s + 1) * n]);
                let at = s0 + s;
                pm.rows_from_standard(model, w, qd, &mut known_at, &mut block[at * n * np..(at + 1) * n * np]);
                for (j, k) in known.iter_mut().enumerate() {
                    k[b0 + at] = known_at[j];
                }
            }
        }
        for (si, &e) in pm.structure.iter().enumerate() {
            for (s, d) in series[si][b0..b0 + len].iter_mut().enumerate() {
                *d = RowsView::new(&block[s * n * np..(s + 1) * n * np], np).get(e);
            }
        }
    }
}

/// The full-rate inputs of the decimation over a range of samples held in memory: `Y` (the
/// torque less the known parameters') and every series of `W`; and the known parameters'
/// torque. Held as computed, so that observations with different dead bands share them: each
/// zeroes its rest samples at the decimation's input ([`FullRate::decimate`]).
struct FullRate {
    range: std::ops::Range<usize>,
    tau: Vec<Vec<f64>>,
    series: Vec<f64>,
    known: Vec<Vec<f64>>,
}

impl FullRate {
    fn new(model: &Model, pm: &ParameterModel, log: &Log, p: &Processing, js: &JointStates, range: std::ops::Range<usize>, spare: &mut Vec<Vec<f64>>) -> FullRate {
        let n = model.dof();
        let whole = js.whole();
        let states = States { range: range.clone(), ..whole.states() };
        let (series, known) = observation_series_in(model, pm, &states, p.threads, log.len(), spare);
        // Known parameters: their torque is not to be explained by the identified ones.
        let tau: Vec<Vec<f64>> = (0..n)
            .map(|j| {
                let mut t = vec![0.0; range.len()];
                torque_less_known(&log.tau[j][range.clone()], known.get(j).map(|k| k.as_slice()), &mut t);
                t
            })
            .collect();
        FullRate { range, tau, series, known }
    }

    /// The decimated inputs `[Y, every series of W, |qd| (with a dead band)]` of the samples
    /// `sub` (within the range), and the known parameters' torque over them; with `mask` (the
    /// dead band before the filter, per joint), the samples where a joint's speed is below
    /// it taken as zeros in its torque and in every series of its rows, as [`mask_rest`] does.
    #[allow(clippy::too_many_arguments)]
    fn decimate(&self, pm: &ParameterModel, js: &JointStates, sub: std::ops::Range<usize>, dead_band: bool, mask: Option<&[f64]>, r: usize, p: &Processing) -> Result<(Vec<Vec<f64>>, Vec<Vec<f64>>)> {
        let (len, off) = (self.range.len(), sub.start - self.range.start);
        let part = off..off + sub.len();
        let mut inputs: Vec<&[f64]> = self.tau.iter().map(|t| &t[part.clone()]).collect();
        inputs.extend(self.series.chunks(len.max(1)).map(|x| &x[part.clone()]));
        // The velocities only (the whole states' accelerations are not needed here).
        let qd: Vec<std::borrow::Cow<[f64]>> = if dead_band || mask.is_some() { (0..self.tau.len()).map(|j| js.qd(j)).collect() } else { Vec::new() };
        if dead_band {
            inputs.extend(qd.iter().map(|v| &v[sub.clone()]));
        }
        let rest = mask.map(|v_min| rest_samples(&qd, sub.clone(), v_min));
        // The |qd| channels after them are never masked.
        let zero: Vec<Option<&[bool]>> = match &rest {
            None => Vec::new(),
            Some(rest) => channel_masks(pm, rest).chain(inputs.iter().skip(self.tau.len() + pm.structure.len()).map(|_| None)).collect(),
        };
        let outputs = crate::signal::decimate_many_zeroed_on(&inputs, &zero, r, p.padding, p.decimate_offset, p.threads)?;
        Ok((outputs, self.known.iter().map(|k| k[part.clone()].to_vec()).collect()))
    }
}

/// One pass over a log in blocks of time: the inputs of the decimation `[Y (the torque minus
/// the known parameters'), every series of W, |qd| (with a dead band), the known parameters'
/// torque (with `known_channels`)]` produced a block at a time from the filtered positions.
struct Pass<'a> {
    model: &'a Model,
    pm: &'a ParameterModel,
    log: &'a Log,
    p: &'a Processing,
    js: &'a JointStates<'a>,
    range: std::ops::Range<usize>,
    dead_band: bool,
    known_channels: bool,
    /// The dead band applied before the parallel filter ([`mask_rest`]).
    mask: Option<&'a [f64]>,
}

impl Pass<'_> {
    fn count(&self) -> usize {
        let n = self.model.dof();
        n + self.pm.structure.len() + if self.dead_band { n } else { 0 } + if self.known_channels { n } else { 0 }
    }
    /// Samples per block: a block's inputs and its series are held together, a quarter of
    /// `processing.series_memory_mib` each.
    fn block(&self) -> usize {
        ((self.p.series_memory_mib << 20) / 4 / (8 * self.count())).max(1)
    }
    /// Samples `sub` of the range of every input into `out`; the block's known torque per
    /// joint (empty without known parameters) returned.
    fn fill(&self, sub: std::ops::Range<usize>, out: &mut [Vec<f64>]) -> Vec<Vec<f64>> {
        let (n, ns) = (self.model.dof(), self.pm.structure.len());
        let at = self.range.start + sub.start..self.range.start + sub.end;
        // The block's states, derived here from the filtered positions (never held whole).
        let states = self.js.block(at.clone());
        // The series straight into the decimation's inputs: no buffer of fresh pages per block
        // (their zeroing by the kernel was a sixth of a factored pass), no copy.
        let mut known = if self.pm.known().is_empty() { Vec::new() } else { vec![vec![0.0; sub.len()]; n] };
        {
            let mut s: Vec<&mut [f64]> = out[n..n + ns].iter_mut().map(|x| x.as_mut_slice()).collect();
            let mut k: Vec<&mut [f64]> = known.iter_mut().map(|x| x.as_mut_slice()).collect();
            series_into(self.model, self.pm, &states.states(), self.p.threads, &mut s, &mut k);
        }
        for j in 0..n {
            torque_less_known(&self.log.tau[j][at.clone()], known.get(j).map(|k| k.as_slice()), &mut out[j]);
        }
        if let Some(v_min) = self.mask {
            let (tau, rest) = out.split_at_mut(n);
            let mut t: Vec<&mut [f64]> = tau.iter_mut().map(|x| x.as_mut_slice()).collect();
            let mut s: Vec<&mut [f64]> = rest[..ns].iter_mut().map(|x| x.as_mut_slice()).collect();
            mask_rest(self.pm, &states.qd, 0..sub.len(), v_min, &mut t, &mut s);
        }
        let mut next = n + ns;
        if self.dead_band {
            for j in 0..n {
                out[next + j].copy_from_slice(&states.qd[j]);
            }
            next += n;
        }
        if self.known_channels {
            for j in 0..n {
                match known.get(j) {
                    Some(k) => out[next + j].copy_from_slice(k),
                    None => out[next + j].fill(0.0),
                }
            }
        }
        known
    }
    /// Every input decimated, handed to `sink` block by block.
    fn run(&self, r: usize, sink: &mut crate::signal::Sink) -> Result<()> {
        let mut fill = |sub: std::ops::Range<usize>, out: &mut [Vec<f64>]| {
            self.fill(sub, out);
        };
        crate::signal::decimate_blocks_into(self.count(), self.range.len(), r, self.p.padding, self.p.decimate_offset, self.block(), &mut fill, sink)
    }
}

/// [`decimate_whole`] with the series produced block by block of time, twice
/// ([`decimate_blocks`](crate::signal::decimate_blocks)): the same result bit for bit, the
/// series of one block in memory at a time (`processing.series_memory_mib`).
fn decimate_in_blocks(pass: &Pass, r: usize) -> Result<(Vec<Vec<f64>>, Vec<Vec<f64>>)> {
    let (n, len) = (pass.model.dof(), pass.range.len());
    let keep_known = pass.p.torque_delay.is_some() && !pass.pm.known().is_empty();
    let mut known_full = if keep_known { vec![vec![0.0; len]; n] } else { Vec::new() };
    let mut fill = |sub: std::ops::Range<usize>, out: &mut [Vec<f64>]| {
        let known = pass.fill(sub.clone(), out);
        for (full, k) in known_full.iter_mut().zip(&known) {
            full[sub.clone()].copy_from_slice(k);
        }
    };
    let outputs = crate::signal::decimate_blocks(pass.count(), len, r, pass.p.padding, pass.p.decimate_offset, pass.block(), &mut fill)?;
    Ok((outputs, known_full))
}

/// The factored observation of one log (`W` never held, [`ObservationMatrix::Factored`]):
/// each block of decimated rows pushed into its joint's triangular factor as it comes, `Y`
/// kept (delayed by a torque delay in seconds), the dead band applied on the way. The
/// joints' factors are updated on `threads` threads.
fn observe_factored(pass: &Pass, st: &Settled, nout: usize, cols: &[Vec<usize>], sampler: Option<(&TorqueSampler, f64)>) -> Result<(Vec<FactoredBlock>, DVector<f64>, Vec<bool>)> {
    let (n, ns) = (pass.model.dof(), pass.pm.structure.len());
    // Per joint: the series of its structural entries, in the order of its columns `cols[j]`.
    let series: Vec<Vec<usize>> = (0..n).map(|j| (0..ns).filter(|&s| pass.pm.structure[s].row == j).collect()).collect();
    let mut acc: Vec<BlockAccumulator> = (0..n).map(|j| BlockAccumulator::new(j * nout..(j + 1) * nout, cols[j].clone())).collect();
    let mut y = vec![0.0; n * nout];
    let mut used = vec![true; n * nout];
    let known_at = n + ns + if pass.dead_band { n } else { 0 };
    let v_min = &st.min_velocity;
    let threads = crate::parallel::thread_count(pass.p.threads, n);
    let mut sink = |at: std::ops::Range<usize>, part: &[Vec<f64>]| {
        // One joint's rows of this block into its factor.
        let joint = |j: usize, acc: &mut BlockAccumulator, y: &mut [f64], used: &mut [bool]| {
            let mut row = vec![0.0; series[j].len() + 1];
            for (i, k) in at.clone().enumerate() {
                if st.is_edge_row(k, nout) || (pass.dead_band && part[n + ns + j][i].abs() < v_min[j]) {
                    used[k] = false;
                    continue;
                }
                let yk = match sampler {
                    Some((s, d)) => s.torque_at(j, d, k) - if pass.known_channels { part[known_at + j][i] } else { 0.0 },
                    None => part[j][i],
                };
                for (x, &si) in row.iter_mut().zip(&series[j]) {
                    *x = part[n + si][i];
                }
                row[series[j].len()] = yk;
                acc.push(&row);
                y[k] = yk;
            }
        };
        let mut work: Vec<(usize, &mut BlockAccumulator, &mut [f64], &mut [bool])> = acc.iter_mut().zip(y.chunks_mut(nout)).zip(used.chunks_mut(nout)).enumerate().map(|(j, ((a, y), u))| (j, a, y, u)).collect();
        if threads <= 1 {
            for (j, a, y, u) in work.iter_mut() {
                joint(*j, a, y, u);
            }
        } else {
            // Joints dealt round-robin: the first ones (the widest rows of a chain) spread.
            let mut groups: Vec<Vec<_>> = (0..threads).map(|_| Vec::new()).collect();
            for (i, w) in work.drain(..).enumerate() {
                groups[i % threads].push(w);
            }
            std::thread::scope(|scope| {
                for g in groups.iter_mut() {
                    let joint = &joint;
                    scope.spawn(move || {
                        for (j, a, y, u) in g.iter_mut() {
                            joint(*j, a, y, u);
                        }
                    });
                }
            });
        }
    };
    pass.run(st.decimate, &mut sink)?;
    Ok((acc.into_iter().map(BlockAccumulator::finish).collect(), DVector::from_vec(y), used))
}

/// `W chi` for each of `values` on the rows of the experiment `x` of a factored observation,
/// by one more pass over its log (`used`: the experiment's rows in use; 0 on the others).
pub fn estimate_in_blocks(model: &Model, pm: &ParameterModel, log: &Log, p: &Processing, x: &ExperimentRows, used: &[bool], values: &[&[f64]]) -> Result<Vec<Vec<f64>>> {
    let (n, nout) = (model.dof(), x.t.len());
    let st = &x.settled;
    let js = JointStates::new(log, p, st.dt, st.lowpass_cutoff)?;
    let pass = Pass { model, pm, log, p, js: &js, range: kept_range(log, st)?, dead_band: false, known_channels: false, mask: st.masks_before_decimation(p).then_some(st.min_velocity.as_slice()) };
    let mut out = vec![vec![0.0; n * nout]; values.len()];
    let mut sink = |at: std::ops::Range<usize>, part: &[Vec<f64>]| {
        for (o, v) in out.iter_mut().zip(values) {
            for (si, e) in pm.structure.iter().enumerate() {
                let c = v[e.col];
                for (i, k) in at.clone().enumerate() {
                    o[e.row * nout + k] += part[n + si][i] * c;
                }
            }
        }
    };
    pass.run(st.decimate, &mut sink)?;
    for o in out.iter_mut() {
        for (e, u) in o.iter_mut().zip(used) {
            if !u {
                *e = 0.0;
            }
        }
    }
    Ok(out)
}

/// The logged torque minus the known parameters' (`a - b`, sample by sample), or a copy, into
/// `out`.
fn torque_less_known(tau: &[f64], known: Option<&[f64]>, out: &mut [f64]) {
    match known {
        Some(k) => {
            for ((o, a), b) in out.iter_mut().zip(tau).zip(k) {
                *o = a - b;
            }
        }
        None => out.copy_from_slice(tau),
    }
}

/// The dead band before the parallel filter: where joint `j`'s velocity `qd[j][range]` is
/// below `v_min[j]`, its torque `tau[j]` and every series of its rows are zeroed (`0 = 0 chi`
/// holds there exactly, and the filter, linear, keeps `Y = W chi` on what it smears).
fn mask_rest(pm: &ParameterModel, qd: &[impl AsRef<[f64]>], range: std::ops::Range<usize>, v_min: &[f64], tau: &mut [&mut [f64]], series: &mut [&mut [f64]]) {
    let rest = rest_samples(qd, range, v_min);
    let masks: Vec<Option<&[bool]>> = channel_masks(pm, &rest).collect();
    let (of_tau, of_series) = masks.split_at(tau.len());
    fn zero_where(xs: &mut [&mut [f64]], zs: &[Option<&[bool]>]) {
        for (x, z) in xs.iter_mut().zip(zs) {
            for (v, _) in x.iter_mut().zip(z.unwrap_or(&[])).filter(|(_, z)| **z) {
                *v = 0.0;
            }
        }
    }
    zero_where(tau, of_tau);
    zero_where(series, of_series);
}

/// The rest samples of experiment `st`'s kept range under its dead band before the
/// decimation (none when its dead band is applied after it): per joint, where the samples of
/// its torque and of its rows' series are taken as zeros at the decimation's input.
pub(crate) fn rest_before_decimation(log: &Log, p: &Processing, st: &Settled) -> Result<Option<Vec<Option<Vec<bool>>>>> {
    if !st.masks_before_decimation(p) {
        return Ok(None);
    }
    let js = JointStates::new(log, p, st.dt, st.lowpass_cutoff)?;
    let qd: Vec<std::borrow::Cow<[f64]>> = (0..st.min_velocity.len()).map(|j| js.qd(j)).collect();
    Ok(Some(rest_samples(&qd, kept_range(log, st)?, &st.min_velocity)))
}

/// Per joint, whether each sample of `qd[j][range]` is at rest (its speed below `v_min[j]`);
/// none for a joint without a dead band.
fn rest_samples(qd: &[impl AsRef<[f64]>], range: std::ops::Range<usize>, v_min: &[f64]) -> Vec<Option<Vec<bool>>> {
    v_min.iter().enumerate().map(|(j, &v)| (v > 0.0).then(|| qd[j].as_ref()[range.clone()].iter().map(|x| x.abs() < v).collect())).collect()
}

/// The rest masks of the decimation's channels `[Y of each joint, every series of W]`: a
/// joint's own for its torque and for each series of its rows.
fn channel_masks<'a>(pm: &'a ParameterModel, rest: &'a [Option<Vec<bool>>]) -> impl Iterator<Item = Option<&'a [bool]>> + 'a {
    let of = |j: usize| rest[j].as_deref();
    (0..rest.len()).map(of).chain(pm.structure.iter().map(move |e| of(e.row)))
}

/// The samples kept after dropping the borders.
pub(crate) fn kept_range(log: &Log, st: &Settled) -> Result<std::ops::Range<usize>> {
    let total = log.len();
    if st.drop_start.saturating_add(st.drop_end).saturating_add(2) >= total {
        return Err(Error::data(&log.source, format!("{total} samples: nothing left after dropping {} + {} border samples", st.drop_start, st.drop_end)));
    }
    Ok(st.drop_start..total - st.drop_end)
}

/// Build the decimated observation system of a log, every processing setting the config
/// leaves out derived from the log (recorded in the experiment's `choices`).
pub fn build_observation(model: &Model, pm: &ParameterModel, log: &Log, p: &Processing) -> Result<Observation> {
    let spectra = super::settle::spectra(p, log);
    let mut v = build_observations(model, pm, log, p, &[p.decimate], &spectra)?;
    v.pop().expect("one observation")
}

/// The observations of one log under one processing but several decimations (`None`: the
/// derived one): the states, the dead band and the full-rate series are computed once for
/// all of them when they fit in memory. An error of one decimation is its own.
pub fn build_observations(model: &Model, pm: &ParameterModel, log: &Log, p: &Processing, decimations: &[Option<usize>], spectra: &[crate::signal::PositionSpectrum]) -> Result<Vec<Result<Observation>>> {
    let ps: Vec<Processing> = decimations.iter().map(|r| Processing { decimate: r.or(p.decimate), ..p.clone() }).collect();
    observe_prepared(model, pm, log, &ps, spectra, &mut None, &mut Vec::new())
}

/// One log's states under one low-pass, with the full-rate series once computed: what every
/// decimation and dead band observed under that low-pass shares ([`observe_prepared`]).
pub struct Prepared<'l> {
    js: JointStates<'l>,
    peaks: std::cell::OnceCell<Vec<f64>>,
    full: Option<FullRate>,
}

impl Prepared<'_> {
    /// The memory its full-rate series hold [bytes].
    pub fn series_bytes(&self) -> usize {
        self.full.as_ref().map_or(0, |f| 8 * (f.series.len() + f.tau.iter().chain(&f.known).map(Vec::len).sum::<usize>()))
    }
    /// Its full-rate series let go (the next observation computes them again).
    pub fn drop_series(&mut self) {
        self.full = None;
    }
    /// Whether it holds its full-rate series.
    pub fn has_series(&self) -> bool {
        self.full.is_some()
    }
    /// Its full-rate series let go, their buffer returned for another low-pass's
    /// ([`observe_prepared`]'s `spare`).
    pub fn take_series(&mut self) -> Option<Vec<f64>> {
        self.full.take().map(|f| f.series)
    }
}

/// The observations of one log under several processings `ps` that share the low-pass (its
/// cut-off, order, `hold_midpoint`, derivatives) but not the decimation or the dead band:
/// the states and the full-rate series (when they fit in `processing.series_memory_mib`) come
/// from `prepared`, computed into it when it is empty or does not cover the samples (into a
/// buffer of `spare` when one is large enough). An error of one processing is its own.
pub fn observe_prepared<'l>(model: &Model, pm: &ParameterModel, log: &'l Log, ps: &[Processing], spectra: &[crate::signal::PositionSpectrum], prepared: &mut Option<Prepared<'l>>, spare: &mut Vec<Vec<f64>>) -> Result<Vec<Result<Observation>>> {
    let n = model.dof();
    for p in ps {
        super::config::check_min_velocity("processing.min_velocity", p.min_velocity.as_ref())?;
        if let Some(b) = &p.min_velocity {
            b.per_joint(n, "processing.min_velocity")?;
        }
    }
    let settled = ps.iter().map(|p| settle_with(p, log, pm.has_coulomb(), pm.len(), Some(spectra))).collect::<Result<Vec<_>>>()?;
    let Some(first) = settled.first() else { return Ok(Vec::new()) };
    if prepared.is_none() {
        // One low-pass for all (the decimation does not change the derived cut-off when it is given).
        *prepared = Some(Prepared { js: JointStates::new(log, &ps[0], first.dt, first.lowpass_cutoff)?, peaks: std::cell::OnceCell::new(), full: None });
    }
    let pr = prepared.as_mut().expect("prepared");
    let mut shapes = Vec::with_capacity(settled.len());
    for (mut st, p) in settled.into_iter().zip(ps) {
        let (js, peaks) = (&pr.js, &pr.peaks);
        st.settle_dead_band(p, n, pm.has_coulomb(), || peaks.get_or_init(|| (0..n).map(|j| super::dead_band::robust_peak_speed(&js.qd(j))).collect()).clone());
        shapes.push(Shape::new(model, pm, log, p, st));
    }
    // The full-rate series over the union of the dense shapes' ranges, once.
    let p = &ps[0];
    let dense: Vec<&Shape> = shapes.iter().zip(ps).filter_map(|(s, p)| s.as_ref().ok().filter(|s| !s.factored(p))).collect();
    let union = dense.iter().map(|s| s.range.clone()).reduce(|a, b| a.start.min(b.start)..a.end.max(b.end));
    let series_bytes = union.as_ref().map_or(0, |u| u.len().saturating_mul(pm.structure.len()).saturating_mul(8));
    let covered = |f: &FullRate, u: &std::ops::Range<usize>| f.range.start <= u.start && u.end <= f.range.end;
    if let Some(u) = &union {
        if series_bytes <= p.series_memory_mib << 20 && !pr.full.as_ref().is_some_and(|f| covered(f, u)) {
            spare.extend(pr.take_series());
            pr.full = Some(FullRate::new(model, pm, log, p, &pr.js, u.clone(), spare));
        }
    }
    Ok(shapes.into_iter().zip(ps).map(|(s, p)| s.and_then(|s| s.observe(model, pm, log, p, &pr.js, pr.full.as_ref()))).collect())
}

/// One decimation's settled processing and the size of its observation.
struct Shape {
    st: Settled,
    range: std::ops::Range<usize>,
    t_dec: Vec<f64>,
    nout: usize,
    dead_band: bool,
    cols: Vec<Vec<usize>>,
    w_bytes: usize,
}

impl Shape {
    fn new(model: &Model, pm: &ParameterModel, log: &Log, p: &Processing, st: Settled) -> Result<Shape> {
        let (n, np) = (model.dof(), pm.len());
        let range = kept_range(log, &st)?;
        let r = st.decimate;
        let t_dec = crate::signal::decimate_many_on(&[&log.t[range.clone()]], r, p.padding, p.decimate_offset, p.threads)?.pop().expect("one signal");
        let nout = t_dec.len();
        let rows_total = n * nout;
        if rows_total <= np {
            return Err(Error::data(&log.source, format!("{rows_total} rows after decimation by {r} for {np} parameters: need more rows than parameters")));
        }
        let edges = st.edge_start + st.edge_end;
        if n * nout.saturating_sub(edges) <= np {
            return Err(Error::data(&log.source, format!("{nout} samples a joint after decimation by {r}, {edges} of them in the decimation filter's transient at the ends: need more rows than the {np} parameters (a longer log, or a smaller processing.decimate)")));
        }
        let dead_band = st.min_velocity.iter().any(|v| *v > 0.0) || p.min_velocity.is_some();
        let cols: Vec<Vec<usize>> = (0..n).map(|j| pm.structure.iter().filter(|e| e.row == j).map(|e| e.col).collect()).collect();
        let w_bytes = rows_total.saturating_mul(np).saturating_mul(8);
        Ok(Shape { st, range, t_dec, nout, dead_band, cols, w_bytes })
    }
    /// `W` is above its memory budget: factored block by block.
    fn factored(&self, p: &Processing) -> bool {
        p.observation_memory_mib == 0 || self.w_bytes > p.observation_memory_mib << 20
    }
    fn mask(&self, p: &Processing) -> Option<&[f64]> {
        self.st.masks_before_decimation(p).then_some(self.st.min_velocity.as_slice())
    }
    fn observe(self, model: &Model, pm: &ParameterModel, log: &Log, p: &Processing, js: &JointStates, full: Option<&FullRate>) -> Result<Observation> {
        let (n, np, nout) = (model.dof(), pm.len(), self.nout);
        let Shape { st, range, t_dec, dead_band, cols, .. } = &self;
        let r = st.decimate;
        let rows_total = n * nout;
        let mask = self.mask(p);
        let pass = |known_channels: bool| Pass { model, pm, log, p, js, range: range.clone(), dead_band: *dead_band, known_channels, mask };
        let experiment = |sampler: Option<TorqueSampler>| ExperimentRows { name: log.source.clone(), t: t_dec.clone(), start: 0, warnings: experiment_warnings(log, pm, st, js, range), settled: st.clone(), sampler, jitter: log.jitter };
        if self.factored(p) {
            let delay = match p.torque_delay {
                None => None,
                Some(TorqueDelay::Seconds(d)) => Some(d),
                Some(TorqueDelay::Auto(_)) => {
                    return Err(Error::setting("processing.torque_delay", format!("\"auto\" scans the delay on the observation matrix W, and {}'s W ({} MiB) is above processing.observation_memory_mib = {}: give the delay in seconds (scan it on a part of the log), or raise the budget", log.source, self.w_bytes >> 20, p.observation_memory_mib)))
                }
            };
            let sampler = delay.map(|_| TorqueSampler::new(&log.tau, &[], range, st, p)).transpose()?;
            let (blocks, y, used) = observe_factored(&pass(delay.is_some() && !pm.known().is_empty()), st, nout, cols, sampler.as_ref().zip(delay))?;
            // Y is delayed already: no sampler.
            let obs = Observation { w: ObservationMatrix::Factored { cols: np, blocks }, y, cols: cols.clone(), joint: (0..rows_total).map(|r| r / nout).collect(), used, experiments: vec![experiment(None)] };
            check_dead_band_rows(&obs, log, st, np)?;
            return Ok(obs);
        }
        let (outputs, known) = match full {
            Some(f) if f.range.start <= range.start && range.end <= f.range.end => f.decimate(pm, js, range.clone(), *dead_band, mask, r, p)?,
            _ => decimate_in_blocks(&pass(false), r)?,
        };
        let sampler = p.torque_delay.map(|_| TorqueSampler::new(&log.tau, &known, range, st, p)).transpose()?;
        // Zeroed on huge pages where the kernel grants them: `W` was a third of a selection's
        // page faults (its rows x parameters, of which each row fills its joint's columns).
        let mut w = DMatrix::from_vec(rows_total, np, crate::parallel::large_zeroed(rows_total * np));
        for (si, e) in pm.structure.iter().enumerate() {
            for k in 0..nout {
                w[(e.row * nout + k, e.col)] = outputs[n + si][k];
            }
        }
        let mut obs = Observation { w: ObservationMatrix::Dense(w), y: DVector::zeros(rows_total), cols: cols.clone(), joint: (0..rows_total).map(|r| r / nout).collect(), used: vec![true; rows_total], experiments: vec![experiment(sampler)] };
        for j in 0..n {
            for k in 0..nout {
                obs.y[j * nout + k] = outputs[j][k];
            }
        }
        obs.leave_out_edges(st);
        if *dead_band {
            obs.apply_dead_band(&outputs[n + pm.structure.len()..], &st.min_velocity);
            check_dead_band_rows(&obs, log, st, np)?;
        }
        Ok(obs)
    }
}

/// More rows than parameters outside the velocity dead band.
fn check_dead_band_rows(obs: &Observation, log: &Log, st: &Settled, np: usize) -> Result<()> {
    if obs.used_rows() <= np {
        let shown: Vec<String> = st.min_velocity.iter().map(|v| format!("{v}")).collect();
        return Err(Error::data(&log.source, format!("fewer rows than parameters outside the velocity dead band |qd| < [{}]", shown.join(", "))));
    }
    Ok(())
}

/// What silently biases an experiment's result: rows at rest with a Coulomb term and no dead
/// band, torque segments flat at their extreme (saturation). (The cut-off and decimation are
/// checked by `settle::concerns` and the selection's scores.)
fn experiment_warnings(log: &Log, pm: &ParameterModel, st: &Settled, js: &JointStates, range: &std::ops::Range<usize>) -> Vec<String> {
    let mut out = Vec::new();
    let name = &log.source;
    if pm.has_coulomb() && st.min_velocity.iter().all(|v| *v == 0.0) {
        let (mut rest, mut total) = (0usize, 0usize);
        for j in 0..js.dof() {
            let v = js.qd(j);
            let s = &v[range.clone()];
            let peak = super::dead_band::robust_peak_speed(s);
            rest += s.iter().filter(|x| x.abs() < super::dead_band::DEAD_BAND_FRACTION * peak).count();
            total += s.len();
        }
        let share = 100.0 * rest as f64 / total.max(1) as f64;
        if share > 1.0 {
            let at = 100.0 * super::dead_band::DEAD_BAND_FRACTION;
            out.push(format!("{name}: {share:.1} % of the rows are at rest (|qd| < {at} % of the peak speed) while a Coulomb term is identified and no dead band is set: sign(qd) follows noise there and biases Fc (set processing.min_velocity)"));
        }
    }
    for (j, t) in log.tau.iter().enumerate() {
        let peak = t.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if peak == 0.0 {
            continue;
        }
        let (mut flat, mut run) = (0usize, 0usize);
        for x in t {
            if x.abs() == peak {
                run += 1;
            } else {
                if run >= 10 {
                    flat += run;
                }
                run = 0;
            }
        }
        if run >= 10 {
            flat += run;
        }
        if flat as f64 > 1e-3 * t.len() as f64 {
            out.push(format!("{name}: the torque of joint {} stays at its extreme {peak} for {flat} samples ({:.2} %): a saturated drive's torque is not the torque the model explains", j + 1, 100.0 * flat as f64 / t.len() as f64));
        }
    }
    out
}

impl Observation {
    /// The rows of one experiment's observation in its decimation filter's transient at the
    /// ends ([`Settled::is_edge_row`]) left out: zeroed, and not counted in the statistics.
    fn leave_out_edges(&mut self, st: &Settled) {
        let nout = self.experiments[0].t.len();
        for r in 0..self.y.len() {
            if st.is_edge_row(r % nout, nout) {
                self.leave_out_row(r);
            }
        }
    }

    /// Row `r` left out: zeroed in `Y` (and `W` when held), not counted in the statistics.
    fn leave_out_row(&mut self, r: usize) {
        self.used[r] = false;
        self.y[r] = 0.0;
        if let ObservationMatrix::Dense(w) = &mut self.w {
            w.row_mut(r).fill(0.0);
        }
    }

    /// Velocity dead band: near rest the Coulomb column sign(qd) is decided by the noise of
    /// the estimated velocity, while the joint's friction is a static force anywhere in
    /// +-Fc; rows whose (decimated) velocity `qd[j]` is below `v_min` are left out (zeroed,
    /// and not counted in the statistics).
    fn apply_dead_band(&mut self, qd: &[Vec<f64>], v_min: &[f64]) {
        let nout = self.experiments[0].t.len();
        for (j, v) in qd.iter().enumerate() {
            for k in 0..nout {
                if v[k].abs() < v_min[j] {
                    self.leave_out_row(j * nout + k);
                }
            }
        }
    }
}
