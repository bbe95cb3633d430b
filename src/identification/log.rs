//! Recorded data for identification: time, positions, (velocities, accelerations), torques,
//! read from CSV or MAT-files and checked (finite values, regular increasing time).

use super::config::{Columns, Gain, Gains};
use crate::error::{Error, Result};
use crate::io::{MatFile, Table};
use std::path::Path;

/// A checked log of `n` joints.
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
}

fn names(given: &Option<Vec<String>>, prefix: &str, n: usize, what: &str) -> Result<Vec<String>> {
    match given {
        Some(v) if v.len() != n => Err(Error::setting(
            format!("columns.{what}"),
            format!("{} names given, the model has {} joints", v.len(), n),
        )),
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

impl Log {
    /// Read a log for a model of `n` joints; `.mat` files as MATLAB 5.0, others as CSV.
    pub fn read(path: &Path, columns: &Columns, gains: &Gains, n: usize, want_derivatives: bool) -> Result<Log> {
        let is_mat = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("mat"));
        let (table, mat) = if is_mat {
            let m = MatFile::read(path)?;
            (m.to_table(), Some(m))
        } else {
            (Table::read_csv(path)?, None)
        };
        let source = path.display().to_string();
        let col = |name: &str| -> Result<Vec<f64>> {
            table.column(name).map_err(|_| {
                Error::data(
                    &source,
                    format!(
                        "missing {} `{name}` (present: {})",
                        if is_mat { "variable" } else { "column" },
                        table.names.join(", ")
                    ),
                )
            })?;
            table.check_finite(name)?;
            Ok(table.column(name)?.to_vec())
        };
        let t = col(columns.t.as_deref().unwrap_or("t"))?;
        let q = names(&columns.q, "q", n, "q")?.iter().map(|c| col(c)).collect::<Result<Vec<_>>>()?;
        let taucols = names(&columns.tau, "tau", n, "tau")?;
        let gain_values = gain_values(gains, mat.as_ref(), n)?;
        let tau = taucols
            .iter()
            .zip(&gain_values)
            .map(|(c, g)| col(c).map(|v| v.into_iter().map(|x| x * g).collect()))
            .collect::<Result<Vec<Vec<f64>>>>()?;
        let (qd, qdd) = if want_derivatives {
            let qd = names(&columns.qd, "qd", n, "qd")?.iter().map(|c| col(c)).collect::<Result<Vec<_>>>()?;
            let qdd = names(&columns.qdd, "qdd", n, "qdd")?.iter().map(|c| col(c)).collect::<Result<Vec<_>>>()?;
            (Some(qd), Some(qdd))
        } else {
            (None, None)
        };
        let dt = check_time(&t, &source)?;
        Ok(Log { source, t, dt, q, qd, qdd, tau })
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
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
            return Err(Error::data(
                source,
                format!("time is not increasing at row {} (t = {} after {})", k + 1, t[k], t[k - 1]),
            ));
        }
    }
    for k in 1..t.len() {
        let step = t[k] - t[k - 1];
        if (step - dt).abs() > 1e-3 * dt {
            return Err(Error::data(
                source,
                format!(
                    "irregular time stamps at row {}: step {} s against a mean of {} s (resample the log first)",
                    k + 1,
                    step,
                    dt
                ),
            ));
        }
    }
    Ok(dt)
}
