//! Recorded data for identification: time, positions, (velocities, accelerations), torques,
//! read from CSV or MAT-files, one file or positions and torques in two, checked (finite
//! values, equal lengths, regular increasing time), and brought to the joint side through the
//! transmission when logged on the motor side.

use super::experiment::{Columns, Experiment, Gain, Gains};
use crate::error::{Error, Result};
use crate::io::{MatFile, Table};
use crate::model::Transmission;
use crate::signal::Jitter;
use std::path::Path;

/// `processing.resample` is accepted up to this multiple of the log's median-step rate.
pub const MAX_RESAMPLE_ABOVE_MEDIAN: f64 = 1.25;

/// Only the samples with `a <= t <= b`.
fn keep_span([a, b]: [f64; 2], source: &str, t: &mut Vec<f64>, q: &mut [Vec<f64>], tau: &mut [Vec<f64>], qd: Option<&mut Vec<Vec<f64>>>, qdd: Option<&mut Vec<Vec<f64>>>) -> Result<()> {
    let rows = t.len();
    let keep: Vec<usize> = (0..rows).filter(|&k| t[k] >= a && t[k] <= b).collect();
    if keep.len() < 2 {
        return Err(Error::data(source, format!("span = [{a}, {b}] s keeps {} samples (the log runs from {} to {} s)", keep.len(), t[0], t[rows - 1])));
    }
    let cut = |x: &mut Vec<f64>| *x = keep.iter().map(|&k| x[k]).collect();
    cut(t);
    q.iter_mut().chain(tau.iter_mut()).for_each(cut);
    qd.into_iter().flatten().for_each(cut);
    qdd.into_iter().flatten().for_each(cut);
    Ok(())
}

/// Every channel onto a uniform grid at `rate` [Hz] from the first stamp: positions by a
/// natural cubic spline, torques and logged rates linearly; the stamps' jitter as logged.
fn resample(rate: f64, source: &str, t: &mut Vec<f64>, q: &mut [Vec<f64>], tau: &mut [Vec<f64>], qd: Option<&mut Vec<Vec<f64>>>, qdd: Option<&mut Vec<Vec<f64>>>) -> Result<Jitter> {
    let j = crate::signal::jitter(t, source)?;
    // A nominal rate a little above the median step's (a 1 kHz controller whose logger's
    // clock runs 0.1 % slow) is what the user means; well above, the resampled log would
    // only interpolate.
    if rate > MAX_RESAMPLE_ABOVE_MEDIAN * j.median_rate() {
        return Err(Error::setting(
            "processing.resample",
            format!("{rate} Hz is well above the log's own rate in {source} (its median step {} s is {:.6} Hz; accepted up to {MAX_RESAMPLE_ABOVE_MEDIAN} x that): resampling does not add information", j.median_step, j.median_rate()),
        ));
    }
    let last = t[t.len() - 1];
    let grid: Vec<f64> = (0..).map(|k| t[0] + k as f64 / rate).take_while(|g| *g <= last + 1e-12 / rate).collect();
    q.iter_mut().for_each(|c| *c = crate::signal::spline_at(t, c, &grid));
    let linear = |x: &mut Vec<Vec<f64>>| x.iter_mut().for_each(|c| *c = crate::signal::linear_at(t, c, &grid));
    tau.iter_mut().for_each(|c| *c = crate::signal::linear_at(t, c, &grid));
    qd.map(linear);
    qdd.map(linear);
    *t = grid;
    Ok(j)
}

/// A checked log of `n` joints, joint side.
#[derive(Debug, Clone)]
pub struct Log {
    pub source: String,
    pub t: Vec<f64>,
    /// Mean sampling period `(t_last - t_first) / (N - 1)`.
    pub dt: f64,
    pub q: Vec<Vec<f64>>,
    pub qd: Option<Vec<Vec<f64>>>,
    pub qdd: Option<Vec<Vec<f64>>>,
    /// Joint torques: command times drive gain where gains are given.
    pub tau: Vec<Vec<f64>>,
    /// The time stamps as logged, when the log was resampled onto a uniform grid.
    pub jitter: Option<Jitter>,
}

/// A data file opened as a table of named columns (MAT: its vectors).
struct DataFile {
    table: Table,
    mat: Option<MatFile>,
    source: String,
}

impl DataFile {
    fn open(path: &Path) -> Result<DataFile> {
        let is_mat = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("mat"));
        let (table, mat) = if is_mat {
            let m = MatFile::read(path)?;
            (m.to_table(), Some(m))
        } else {
            (Table::read_csv(path)?, None)
        };
        Ok(DataFile { table, mat, source: path.display().to_string() })
    }

    /// A finite column by name; a missing one lists those present.
    fn column(&self, name: &str) -> Result<Vec<f64>> {
        let what = if self.mat.is_some() { "variable" } else { "column" };
        if let Some(why) = self.mat.as_ref().filter(|_| !self.table.has(name)).and_then(|m| m.shape_problem(name)) {
            return Err(Error::data(&self.source, why));
        }
        let present: Vec<String> = self.table.names.iter().map(|n| crate::io::printable(n)).collect();
        self.table.column(name).map_err(|_| Error::data(&self.source, format!("missing {what} `{}` (present: {})", crate::io::printable(name), present.join(", "))))?;
        self.table.check_finite(name)?;
        Ok(self.table.column(name)?.to_vec())
    }

    fn columns(&self, given: &Option<Vec<String>>, prefix: &str, n: usize, key: &str) -> Result<Vec<Vec<f64>>> {
        names(given, prefix, n, key)?.iter().map(|c| self.column(c)).collect()
    }
}

fn names(given: &Option<Vec<String>>, prefix: &str, n: usize, what: &str) -> Result<Vec<String>> {
    match given {
        Some(v) if v.len() != n => Err(Error::setting(format!("columns.{what}"), format!("{} names given, the model has {} joints", v.len(), n))),
        Some(v) => Ok(v.clone()),
        None => Ok((1..=n).map(|j| format!("{prefix}{j}")).collect()),
    }
}

/// The torque gain of each joint: a number or a MAT scalar, default 1.
fn gain_values(gains: &Gains, mat: Option<&MatFile>, n: usize) -> Result<Vec<f64>> {
    let values: Vec<f64> = match &gains.tau {
        None => vec![1.0; n],
        Some(g) if g.len() != n => return Err(Error::setting("gains.tau", format!("{} gains given, the model has {} joints", g.len(), n))),
        Some(g) => g
            .iter()
            .map(|g| match g {
                Gain::Value(v) => Ok(*v),
                Gain::Variable(name) => match mat {
                    Some(m) => m.scalar(name),
                    None => Err(Error::setting("gains.tau", format!("`{name}`: a CSV file has no scalar variables; give the gain as a number"))),
                },
            })
            .collect::<Result<Vec<_>>>()?,
    };
    if let Some(g) = values.iter().find(|g| !g.is_finite() || **g == 0.0) {
        return Err(Error::setting("gains.tau", format!("gain {g} must be finite and non-zero")));
    }
    Ok(values)
}

/// What a log needs besides its files.
#[derive(Debug, Clone, Copy)]
pub struct LogSpec<'a> {
    pub columns: &'a Columns,
    pub gains: &'a Gains,
    /// Joints of the model.
    pub n: usize,
    /// Read logged velocities, and accelerations.
    pub velocities: bool,
    pub accelerations: bool,
    /// The transmission, for logs recorded on the motor side.
    pub motor_side: Option<&'a Transmission>,
    /// Resample onto a uniform grid at this rate [Hz] (irregular time stamps).
    pub resample: Option<f64>,
}

impl Log {
    /// Read a one-file log with a time column for a model of `n` joints; `.mat` files as
    /// MATLAB 5.0, others as CSV.
    pub fn read(path: &Path, columns: &Columns, gains: &Gains, n: usize, want_derivatives: bool) -> Result<Log> {
        Self::read_experiment(&Experiment::file(path), &LogSpec { columns, gains, n, velocities: want_derivatives, accelerations: want_derivatives, motor_side: None, resample: None })
    }

    /// Read an experiment: positions and torques (one file or two), timed by a column or by
    /// its rate, brought to the joint side.
    pub fn read_experiment(e: &Experiment, spec: &LogSpec) -> Result<Log> {
        let n = spec.n;
        // Two files are parsed side by side (parsing text is most of reading a log).
        let (pos, tor) = if e.torques == e.positions {
            (DataFile::open(&e.positions)?, None)
        } else {
            let (p, t) = std::thread::scope(|s| {
                let t = s.spawn(|| DataFile::open(&e.torques));
                (DataFile::open(&e.positions), t.join().expect("the torque file's reader panicked"))
            });
            (p?, Some(t?))
        };
        let torques = tor.as_ref().unwrap_or(&pos);
        let source = e.display();
        let mut q = pos.columns(&spec.columns.q, "q", n, "q")?;
        let gains = gain_values(spec.gains, torques.mat.as_ref(), n)?;
        let mut tau: Vec<Vec<f64>> = torques.columns(&spec.columns.tau, "tau", n, "tau")?.into_iter().zip(&gains).map(|(v, g)| v.into_iter().map(|x| x * g).collect()).collect();
        let mut qd = spec.velocities.then(|| pos.columns(&spec.columns.qd, "qd", n, "qd")).transpose()?;
        let mut qdd = spec.accelerations.then(|| pos.columns(&spec.columns.qdd, "qdd", n, "qdd")).transpose()?;
        let rows = q[0].len();
        if tau[0].len() != rows {
            return Err(Error::data(&source, format!("{} has {rows} rows but {} has {}: positions and torques must be sampled together", e.positions.display(), e.torques.display(), tau[0].len())));
        }
        more_joints_than_model(&pos, torques, spec.columns, n)?;
        let mut t = sample_times(e, &pos, spec.columns, rows)?;
        if let Some(tor) = &tor {
            paired_times(&t, tor, spec.columns)?;
        }
        if let Some(span) = e.span {
            keep_span(span, &source, &mut t, &mut q, &mut tau, qd.as_mut(), qdd.as_mut())?;
        }
        let mut jitter = None;
        if let Some(rate) = spec.resample {
            jitter = Some(resample(rate, &source, &mut t, &mut q, &mut tau, qd.as_mut(), qdd.as_mut())?);
        }
        let dt = check_time(&t, &source)?;
        if let Some(tr) = spec.motor_side {
            to_joint_side(tr, &mut q, &mut tau, qd.as_mut(), qdd.as_mut());
        }
        Ok(Log { source, t, dt, q, qd, qdd, tau, jitter })
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// A log with joint columns beyond the model's (`q3` for a two-joint model) read by the
/// default names would be identified from its first joints only: refused, unless the
/// config names the columns.
fn more_joints_than_model(pos: &DataFile, tor: &DataFile, columns: &Columns, n: usize) -> Result<()> {
    for (file, given, prefix) in [(pos, &columns.q, "q"), (tor, &columns.tau, "tau")] {
        let extra = format!("{prefix}{}", n + 1);
        if given.is_none() && file.table.has(&extra) {
            return Err(Error::data(
                &file.source,
                format!("has a column `{extra}` but the model has {n} joint{}: the log is of another robot (or name the {n} columns to use in [columns] {prefix})", if n == 1 { "" } else { "s" }),
            ));
        }
    }
    Ok(())
}

/// Two files that both carry a time column must be sampled together: their stamps agree to
/// half a sample, row by row.
fn paired_times(t: &[f64], tor: &DataFile, columns: &Columns) -> Result<()> {
    let t_name = columns.t.as_deref().unwrap_or("t");
    if !tor.table.has(t_name) || t.len() < 2 {
        return Ok(());
    }
    let tt = tor.column(t_name)?;
    let half = 0.5 * (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    let (k, worst) = t.iter().zip(&tt).map(|(a, b)| (a - b).abs()).enumerate().fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    if worst > half {
        return Err(Error::data(
            &tor.source,
            format!("its time column `{t_name}` disagrees with the positions' by {worst} s at row {} ({} s against {} s), more than half a sample: positions and torques must be sampled together (a constant lag is processing.torque_delay)", k + 2, tt[k], t[k]),
        ));
    }
    Ok(())
}

/// The sample times: `k / rate`, or the time column (both given: they must agree).
fn sample_times(e: &Experiment, pos: &DataFile, columns: &Columns, rows: usize) -> Result<Vec<f64>> {
    let t_name = columns.t.as_deref().unwrap_or("t");
    let logged = pos.table.has(t_name).then(|| pos.column(t_name)).transpose()?;
    match (e.rate, logged) {
        (Some(rate), logged) => {
            if !(rate > 0.0 && rate.is_finite()) {
                return Err(Error::setting("data.rate", format!("{rate}: expected a positive sampling rate in Hz")));
            }
            if rows > 0 && (rows - 1) as f64 / rate > 1e9 {
                return Err(Error::setting("data.rate", format!("{rate} Hz over {rows} rows spans more than 1e9 s")));
            }
            if let Some(t) = &logged {
                let dt = check_time(t, &pos.source)?;
                if (dt * rate - 1.0).abs() > 1e-3 {
                    return Err(Error::data(&pos.source, format!("`rate = {rate}` disagrees with its time column `{t_name}` (mean step {dt} s, {} Hz)", 1.0 / dt)));
                }
                return Ok(t.clone());
            }
            Ok((0..rows).map(|k| k as f64 / rate).collect())
        }
        (None, Some(t)) => Ok(t),
        (None, None) => Err(Error::data(&pos.source, format!("no time column `{t_name}` (present: {}): name it in [columns] t, or give the sampling rate with `rate`", pos.table.names.join(", ")))),
    }
}

/// Motor positions, torques and rates to the joint side, sample by sample.
fn to_joint_side(tr: &Transmission, q: &mut [Vec<f64>], tau: &mut [Vec<f64>], qd: Option<&mut Vec<Vec<f64>>>, qdd: Option<&mut Vec<Vec<f64>>>) {
    let n = q.len();
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    let rows = q[0].len();
    let mut convert = |x: &mut [Vec<f64>], f: &dyn Fn(&[f64], &mut [f64])| {
        for k in 0..rows {
            for j in 0..n {
                a[j] = x[j][k];
            }
            f(&a, &mut b);
            for j in 0..n {
                x[j][k] = b[j];
            }
        }
    };
    convert(q, &|m, out| tr.joint_positions(m, out));
    convert(tau, &|m, out| tr.joint_torques(m, out));
    if let Some(v) = qd {
        convert(v, &|m, out| tr.joint_rates(m, out));
    }
    if let Some(v) = qdd {
        convert(v, &|m, out| tr.joint_rates(m, out));
    }
}

/// Time must increase with a regular step (within 0.1 %); returns the mean step.
pub fn check_time(t: &[f64], source: &str) -> Result<f64> {
    if t.len() < 3 {
        return Err(Error::data(source, format!("only {} samples", t.len())));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    for k in 1..t.len() {
        if !(t[k] > t[k - 1]) {
            return Err(Error::data(source, format!("time is not increasing at row {} (t = {} after {})", k + 1, t[k], t[k - 1])));
        }
    }
    if let Some(k) = (1..t.len()).find(|&k| ((t[k] - t[k - 1]) - dt).abs() > 1e-3 * dt) {
        let j = crate::signal::jitter(t, source)?;
        return Err(Error::data(
            source,
            format!(
                "irregular time stamps at row {}: step {} s against a mean of {} s; the worst gap is {} s at row {} (step std {:.3e} s, {} steps longer than 1.5 median steps): set `[processing] resample = HZ` to interpolate every channel onto a uniform grid (the median step {} s is {} Hz)",
                k + 1,
                t[k] - t[k - 1],
                dt,
                j.max_step,
                j.max_row,
                j.std_step,
                j.gaps,
                j.median_step,
                crate::base::format_sig(j.median_rate(), 6)
            ),
        ));
    }
    Ok(dt)
}
