//! Studies of the ILIC settings: one scenario run for each value of one setting (window size
//! `T_obs`, update rate `f_i`, controller rate `f_e`, `%sigma_max`, low-pass), and for each
//! formulation, summarised as windows to convergence, settled bias and tracking error.

use super::{run_ilic, Formulation, IlicRun, IlicSettings};
use crate::error::{Error, Result};
use crate::simulation::Scenario;
use serde::Serialize;

/// The setting a sweep varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SweepKey {
    /// Window length `T_obs` [s].
    TObs,
    /// Update rate `f_i` [Hz] (overlapping windows when above `1 / T_obs`).
    UpdateRate,
    /// Controller rate `f_e` [Hz] (paper section V-B); the plant's RK4 sub-step is kept.
    Rate,
    /// `%sigma_max`.
    SigmaMax,
    /// Low-pass cut-off of the identifier [Hz].
    Lowpass,
}

impl std::str::FromStr for SweepKey {
    type Err = Error;
    fn from_str(s: &str) -> Result<SweepKey> {
        Ok(match s {
            "t_obs" => SweepKey::TObs,
            "update_rate" | "f_i" => SweepKey::UpdateRate,
            "rate" | "f_e" => SweepKey::Rate,
            "sigma_max" => SweepKey::SigmaMax,
            "lowpass" => SweepKey::Lowpass,
            o => return Err(Error::setting("--sweep", format!("`{o}`: expected t_obs, update_rate, rate, sigma_max or lowpass"))),
        })
    }
}

/// A sweep request, parsed from `KEY=V1,V2,...`.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub key: SweepKey,
    pub values: Vec<f64>,
}

impl std::str::FromStr for Sweep {
    type Err = Error;
    fn from_str(s: &str) -> Result<Sweep> {
        let (k, v) = s.split_once('=').ok_or_else(|| Error::setting("--sweep", format!("`{s}`: expected KEY=V1,V2,...")))?;
        let values = v
            .split(',')
            .map(|x| x.trim().parse::<f64>().ok().filter(|x| x.is_finite() && *x > 0.0))
            .collect::<Option<Vec<f64>>>()
            .ok_or_else(|| Error::setting("--sweep", format!("`{v}`: expected positive numbers separated by commas")))?;
        if values.is_empty() {
            return Err(Error::setting("--sweep", "no values"));
        }
        Ok(Sweep { key: k.trim().parse()?, values })
    }
}

/// One run of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepRow {
    pub value: f64,
    pub formulation: Formulation,
    /// Windows before the first event (payload), the ones summarised here.
    pub windows: usize,
    /// The first window from which every essential parameter stays within the tolerance up
    /// to the first event; `None`: not within it by then.
    pub converged_at: Option<usize>,
    /// Its end time [s].
    pub converged_t: Option<f64>,
    /// Signed relative error of each parameter at the last window before the first event;
    /// `None` for a parameter that is not essential there (%sigma >= sigma_max or not excited).
    pub settled_bias: Vec<Option<f64>>,
    /// Largest |settled bias| over the essential parameters.
    pub max_bias: f64,
    /// Tracking error `||e|| / ||q - mean(q)||` of the first window (under chi^0) and of the
    /// last window before the first event.
    pub tracking_first: f64,
    pub tracking_settled: f64,
    pub elapsed_s: f64,
}

/// A sweep's results.
#[derive(Debug, Clone, Serialize)]
pub struct SweepResult {
    pub key: SweepKey,
    pub tolerance: f64,
    pub names: Vec<String>,
    pub rows: Vec<SweepRow>,
}

fn apply(base: &Scenario, key: SweepKey, value: f64) -> Scenario {
    let mut s = base.clone();
    let mut set: IlicSettings = s.ilic.clone().unwrap_or_default();
    match key {
        SweepKey::TObs => set.t_obs = Some(value),
        SweepKey::UpdateRate => set.update_rate = Some(value),
        SweepKey::SigmaMax => set.sigma_max = value,
        SweepKey::Lowpass => set.lowpass = value,
        SweepKey::Rate => {
            // Same plant integration step whatever the controller rate.
            s.substeps = ((s.substeps as f64 * s.rate / value).round() as usize).max(1);
            s.rate = value;
        }
    }
    s.ilic = Some(set);
    s
}

/// Summarise a run: windows ending before the first event only.
pub fn summarise(r: &IlicRun, value: f64, tolerance: f64, sigma_max: f64, first_event: Option<f64>) -> Result<SweepRow> {
    let n_pre = r.windows.iter().take_while(|w| first_event.is_none_or(|t| w.t_end <= t)).count();
    if n_pre == 0 {
        return Err(Error::setting("ilic", "no complete window before the first event"));
    }
    let pre = &r.windows[..n_pre];
    let last = &pre[n_pre - 1];
    let p = r.names.len();
    let essential: Vec<bool> = (0..p).map(|i| last.std_pct[i].is_some_and(|s| s < sigma_max)).collect();
    let err = |w: &super::WindowReport, i: usize| (w.chi[i] - w.truth[i]) / w.truth[i].abs().max(f64::MIN_POSITIVE);
    let within = |w: &super::WindowReport| (0..p).all(|i| !essential[i] || err(w, i).abs() < tolerance);
    let mut converged_at = None;
    for k in (0..n_pre).rev() {
        if within(&pre[k]) {
            converged_at = Some(k + 1);
        } else {
            break;
        }
    }
    let settled_bias: Vec<Option<f64>> = (0..p).map(|i| essential[i].then(|| err(last, i))).collect();
    Ok(SweepRow {
        value,
        formulation: r.formulation,
        windows: n_pre,
        converged_at,
        converged_t: converged_at.map(|k| pre[k - 1].t_end),
        max_bias: settled_bias.iter().flatten().fold(0.0_f64, |a, b| a.max(b.abs())),
        settled_bias,
        tracking_first: pre[0].tracking_error_rel,
        tracking_settled: last.tracking_error_rel,
        elapsed_s: r.elapsed_s,
    })
}

/// Run the scenario once per value and formulation.
pub fn run_sweep(base: &Scenario, sweep: &Sweep, formulations: &[Formulation], tolerance: f64) -> Result<SweepResult> {
    let first_event = base.events.iter().map(|e| e.t).reduce(f64::min);
    let mut rows = Vec::new();
    let mut names = Vec::new();
    for &v in &sweep.values {
        let s = apply(base, sweep.key, v);
        let sigma_max = s.ilic.as_ref().map_or(15.0, |i| i.sigma_max);
        for &f in formulations {
            let r = run_ilic(&s, Some(f)).map_err(|e| Error::numerical(format!("{:?} = {v}, {f:?}: {e}", sweep.key)))?;
            names = r.names.clone();
            rows.push(summarise(&r, v, tolerance, sigma_max, first_event)?);
        }
    }
    Ok(SweepResult { key: sweep.key, tolerance, names, rows })
}

impl SweepResult {
    /// A Markdown table.
    pub fn table(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let key = serde_json::to_value(self.key).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default();
        let _ = writeln!(s, "### Sweep of `{key}` (converged: every essential parameter within {:.0e} from then on)\n", self.tolerance);
        let mut head = format!("| {key} | formulation | windows | converged at k | t [s] |");
        for n in &self.names {
            let _ = write!(head, " bias {n} |");
        }
        head.push_str(" max bias | tracking chi^0 | tracking settled |");
        let _ = writeln!(s, "{head}");
        let _ = writeln!(s, "|{}", "---|".repeat(8 + self.names.len()));
        for r in &self.rows {
            let conv = r.converged_at.map_or("not".into(), |k| k.to_string());
            let t = r.converged_t.map_or("-".into(), |t| format!("{t:.1}"));
            let mut row = format!("| {} | {:?} | {} | {conv} | {t} |", r.value, r.formulation, r.windows);
            for b in &r.settled_bias {
                let _ = write!(row, " {} |", b.map_or("-".into(), |b| format!("{b:+.1e}")));
            }
            let _ = writeln!(s, "{row} {:.1e} | {:.2e} | {:.2e} |", r.max_bias, r.tracking_first, r.tracking_settled);
        }
        s
    }
}
