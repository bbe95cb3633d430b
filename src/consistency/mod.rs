//! Physically consistent identification ([WKS]; paper section III asks for parameters a
//! controller can use): the standard parameters `chi_st` that minimise the same residual as
//! IDIM-LS subject to every body being realisable by a mass distribution (its 4x4
//! pseudo-inertia positive semi-definite) and every rotor inertia and friction term being
//! non-negative; the base parameters are then `K chi_st` of a physical robot.
//!
//! The data cannot see every standard direction (that is why base parameters exist), so
//! those are chosen by a regulariser toward a prior (the model file's values, e.g. CAD from a
//! URDF): the entropic divergence of each body from its prior ([`divergence`]), weighted so
//! that the fit's relative error rises by at most `max_error_rise` (1 %) over the best
//! consistent fit. The constraint then holds by construction: the divergence is finite only
//! inside the physical set, and the solver ([`newton`]) never leaves it.

mod covariance;
pub mod divergence;
mod newton;
mod problem;

pub use problem::Prior;

use crate::error::{Error, Result};
use crate::model::Model;
use crate::parameters::{Carrier, ParameterModel};
use crate::spatial::BodyInertia;
use nalgebra::{DMatrix, DVector};
use problem::Problem;
use serde::{Deserialize, Serialize};

/// Whether the estimate is constrained to the physical set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ConsistencyMode {
    /// Plain least squares (the default).
    #[default]
    None,
    /// Every body's pseudo-inertia positive semi-definite, `Ia, Fv, Fc >= 0` (the linear
    /// matrix inequalities of [WKS]).
    Lmi,
}

/// The regulariser's weight: chosen from the data, or given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PriorWeight {
    /// The largest weight whose fit error stays within `max_error_rise` of the best
    /// consistent fit.
    Auto,
    /// The end of the path: the best consistent fit, the prior deciding only what the data
    /// cannot see at all (IDIM-ILIC's choice: a window's smallest essential parameters carry
    /// 1e-6 of the torque, and any error budget would hand them to the prior).
    Minimal,
    Fixed(f64),
}

impl Serialize for PriorWeight {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            PriorWeight::Auto => s.serialize_str("auto"),
            PriorWeight::Minimal => s.serialize_str("minimal"),
            PriorWeight::Fixed(v) => s.serialize_f64(*v),
        }
    }
}

impl<'de> Deserialize<'de> for PriorWeight {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Text(String),
            Number(f64),
        }
        match Raw::deserialize(d)? {
            Raw::Text(t) if t == "auto" => Ok(PriorWeight::Auto),
            Raw::Text(t) if t == "minimal" => Ok(PriorWeight::Minimal),
            Raw::Text(t) => Err(serde::de::Error::custom(format!("prior_weight = \"{t}\": use \"auto\", \"minimal\" or a positive number"))),
            Raw::Number(v) => Ok(PriorWeight::Fixed(v)),
        }
    }
}

/// Bounds on one link (`[[consistency.link]]`), in its joint's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkBounds {
    /// 1-based.
    pub joint: usize,
    /// `[min, max]` kg.
    pub mass: Option<[f64; 2]>,
    /// The corners of a box the centre of mass must stay in [m].
    pub com_min: Option<[f64; 3]>,
    pub com_max: Option<[f64; 3]>,
}

/// The `[consistency]` table: the regulariser and optional bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Consistency {
    /// Default `"auto"`.
    pub prior_weight: PriorWeight,
    /// The relative rise of the fit error the automatic weight may cost. Default 0.01.
    pub max_error_rise: f64,
    /// `[min, max]` kg for the sum of the link masses.
    pub total_mass: Option<[f64; 2]>,
    #[serde(rename = "link")]
    pub links: Vec<LinkBounds>,
}

impl Default for Consistency {
    fn default() -> Self {
        Consistency { prior_weight: PriorWeight::Auto, max_error_rise: 0.01, total_mass: None, links: Vec::new() }
    }
}

impl Consistency {
    pub fn check(&self) -> Result<()> {
        if let PriorWeight::Fixed(v) = self.prior_weight {
            if !(v > 0.0 && v.is_finite() && v <= 1e6) {
                return Err(Error::setting("consistency.prior_weight", format!("{v}: must be \"auto\" or in (0, 1e6]")));
            }
        }
        if !(self.max_error_rise > 0.0 && self.max_error_rise <= 1.0) {
            return Err(Error::setting("consistency.max_error_rise", format!("{}: must be in (0, 1]", self.max_error_rise)));
        }
        Ok(())
    }
}

/// One body of the consistent solution.
#[derive(Debug, Clone, Serialize)]
pub struct BodyReport {
    pub joint: usize,
    pub name: String,
    pub mass: f64,
    /// Centre of mass in the joint's frame [m].
    pub com: [f64; 3],
    /// Smallest eigenvalue of the pseudo-inertia (`> 0`: physical).
    pub margin: f64,
    /// Entropic divergence from the prior body.
    pub divergence: f64,
}

/// The physically consistent estimate.
#[derive(Debug, Clone, Serialize)]
pub struct ConsistentSolution {
    /// Every standard parameter (known ones at their values, those outside the
    /// identification at the prior's).
    pub standard: Vec<f64>,
    /// The identified columns, `K chi_st`.
    pub values: Vec<f64>,
    pub prior_weight: f64,
    pub weight_reason: String,
    pub relative_error_pct: f64,
    /// The unconstrained least squares' error on the same rows.
    pub unconstrained_error_pct: f64,
    /// The best consistent fit (at the smallest weight tried).
    pub best_consistent_error_pct: f64,
    pub bodies: Vec<BodyReport>,
    /// The drive terms' divergence from the prior, summed.
    pub drive_divergence: f64,
    /// Standard parameters set by the prior rather than the data (model resolution below
    /// 1/2: the data's share of their curvature).
    pub undetermined: Vec<String>,
    /// Bounds the solution presses against.
    pub active_bounds: Vec<String>,
    pub warnings: Vec<String>,
    pub notes: Vec<String>,
    pub newton_steps: usize,
    /// The standard deviation of each identified column per unit of the residual's
    /// `sigma_rho`: the local covariance of the regularised problem, `K H^-1 (2 H_data) H^-1
    /// K'` scaled to the torque (H the full Hessian at the solution). It reduces to IDIM-LS's
    /// `sqrt(diag((W'W)^-1))` (paper eq. 9) as the prior's weight goes to zero; a larger weight
    /// lends the prior's confidence to the directions the data see poorly.
    pub std_per_sigma: Vec<f64>,
}

/// The prior of a model: its standard values, and for asymmetric friction the model's
/// symmetric values.
pub fn prior_of(model: &Model, pm: &ParameterModel) -> Prior {
    Prior { standard: model.standard_parameters(), columns: pm.values_of(model), body_floor: 1e-4 }
}

/// The weights of the path, from the prior's side to the data's.
fn weights(settings: &Consistency) -> Vec<f64> {
    let mut w: Vec<f64> = (0..=8).map(|k| 10f64.powi(-k)).collect();
    if let PriorWeight::Fixed(v) = settings.prior_weight {
        w.retain(|x| *x > v * 1.000001);
        w.push(v);
    }
    w
}

/// The consistent estimate from the triangular factor `r_aug` of `[W | Y]` (any factor
/// with `R' R = [W | Y]' [W | Y]` over the rows used, weighted for WLS), the unconstrained
/// values `ls`, a prior and the settings.
pub fn solve(model: &Model, pm: &ParameterModel, r_aug: &DMatrix<f64>, ls: &[f64], prior: &Prior, settings: &Consistency) -> Result<ConsistentSolution> {
    settings.check()?;
    let pb = Problem::build(model, pm, r_aug, ls, prior, settings)?;
    let mut steps = 0;
    let from = pb.start.clone();
    let (stage, reason, best) = match settings.prior_weight {
        PriorWeight::Fixed(v) => {
            let st = newton::path(&pb, &from, &weights(settings), &mut steps)?.pop().expect("one weight at least");
            let best = st.fit.sqrt();
            (st, format!("set in the config ({v:e})"), best)
        }
        PriorWeight::Auto => auto_weight(&pb, &from, settings.max_error_rise, &mut steps, false)?,
        PriorWeight::Minimal => auto_weight(&pb, &from, settings.max_error_rise, &mut steps, true)?,
    };
    let floor = pb.floor.sqrt();
    report(model, pm, &pb, &stage, reason, [100.0 * floor, 100.0 * best], steps)
}

/// The path to the smallest weight, then the largest weight whose error is within `rise`
/// of the best consistent fit (refined between grid points by bisection on `log lambda`).
fn auto_weight(pb: &Problem, from: &[f64], rise: f64, steps: &mut usize, minimal: bool) -> Result<(newton::Stage, String, f64)> {
    let grid = weights(&Consistency::default());
    // Where Newton cannot solve a smaller weight of the grid (the data's own least squares
    // badly conditioned in the physical set's interior), the path stops at the last weight
    // solved, and the reason says so.
    let (mut stages, stopped) = newton::path_until_failure(pb, from, &grid, steps)?;
    let stopped_note = stopped.map(|(l, e)| format!("; the path stopped above weight {l:.0e}, where Newton did not converge ({e})"));
    if stopped_note.is_some() {
        let (st, reason, best) = choose_on_path(pb, stages, rise, steps, minimal)?;
        return Ok((st, reason + stopped_note.as_deref().unwrap_or(""), best));
    }
    // Below the grid, on until the best consistent fit is found: the fit reaches the least
    // squares' own (the data are consistent), or stops improving at the precision the
    // weight is chosen with.
    let ls = pb.floor.sqrt();
    loop {
        let last = stages.last().expect("a grid");
        let e = last.fit.sqrt();
        let improving = stages.len() < 2 || stages[stages.len() - 2].fit.sqrt() - e > 1e-2 * rise * e;
        if e <= (1.0 + 0.1 * rise) * ls + 1e-13 || !improving || last.lambda < 1e-16 {
            break;
        }
        let lambda = last.lambda / 10.0;
        let mut x = last.x.clone();
        // Below the grid the path only refines the best fit: it stops (keeping the last
        // point) where Newton cannot go on, or where a body comes within round-off of the
        // edge (its pseudo-inertia's eigenvalues 1e-9 apart), so the answer stays strictly
        // physical in floating point.
        match newton::minimise(pb, lambda, &mut x) {
            Ok(k) => *steps += k,
            Err(_) => break,
        }
        if pb.thinnest_body(&x) < 1e-9 {
            break;
        }
        let fit = pb.fit(&x);
        stages.push(newton::Stage { lambda, x, fit });
    }
    choose_on_path(pb, stages, rise, steps, minimal)
}

/// The weight of the path's stages: the smallest (`minimal`), or the largest whose fit is
/// within `rise` of the best (refined by bisection on `log lambda`).
fn choose_on_path(pb: &Problem, mut stages: Vec<newton::Stage>, rise: f64, steps: &mut usize, minimal: bool) -> Result<(newton::Stage, String, f64)> {
    let best = stages.last().expect("a grid").fit.sqrt();
    if minimal {
        let st = stages.pop().expect("a grid");
        let reason = format!("the smallest weight of the path (\"minimal\"): the best consistent fit, {:.4} %", 100.0 * best);
        return Ok((st, reason, best));
    }
    let allowed = (1.0 + rise) * best + 1e-13;
    let pass = |s: &newton::Stage| s.fit.sqrt() <= allowed;
    let first = stages.iter().position(pass).expect("the smallest weight passes");
    let mut chosen = stages[first].clone();
    if first > 0 {
        // Between the failing grid point above and the passing one: bisect on log lambda.
        let (mut hi, mut lo) = (stages[first - 1].lambda.ln(), chosen.lambda.ln());
        let mut x = chosen.x.clone();
        for _ in 0..4 {
            let mid = 0.5 * (hi + lo);
            *steps += newton::minimise(pb, mid.exp(), &mut x)?;
            let st = newton::Stage { lambda: mid.exp(), x: x.clone(), fit: pb.fit(&x) };
            if pass(&st) {
                lo = mid;
                chosen = st;
            } else {
                hi = mid;
                x = chosen.x.clone();
            }
        }
    }
    let reason = format!(
        "the largest weight whose relative error ({:.4} %) is within {:.0} % of the best consistent fit ({:.4} %)",
        100.0 * chosen.fit.sqrt(),
        100.0 * rise,
        100.0 * best
    );
    Ok((chosen, reason, best))
}

fn report(model: &Model, pm: &ParameterModel, pb: &Problem, stage: &newton::Stage, reason: String, [unconstrained, best]: [f64; 2], steps: usize) -> Result<ConsistentSolution> {
    let x = &stage.x;
    let standard = standard_of(model, pm, pb, x);
    let values: Vec<f64> = (&pb.map * DVector::from_column_slice(x)).iter().copied().collect();
    let bodies = body_reports(model, pb, x)?;
    let drive_divergence: f64 = pb.scalars.iter().map(|&(v, x0)| divergence::scalar(x[v], x0).map_or(f64::INFINITY, |d| d.0)).sum();
    if let Some(&(v, _)) = pb.scalars.iter().find(|&&(v, _)| !(x[v] > 0.0)) {
        return Err(Error::numerical(format!("the consistent solve returned {} = {:e}: not physical", pb.names[v], x[v])));
    }
    let curvature = covariance::Curvature::at(pb, stage.lambda, x)?;
    let resolution = curvature.resolution(pb);
    let std_per_sigma = curvature.std_per_sigma(pb);
    let undetermined = (0..pb.len()).filter(|&k| resolution[k] < 0.5).map(|k| pb.names[k].clone()).collect();
    let active_bounds = pb
        .bounds
        .iter()
        .filter(|b| {
            let scale: f64 = b.coef.iter().map(|(i, c)| (c * x[*i]).abs()).sum::<f64>() + b.rhs.abs();
            b.slack(x) <= 1e-3 * scale
        })
        .map(|b| b.label.clone())
        .collect();
    // Sanity: the drive terms positive, the bodies physical; the values finite.
    if values.iter().chain(&standard).any(|v| !v.is_finite()) {
        return Err(Error::numerical("the consistent solve produced a non-finite value"));
    }
    Ok(ConsistentSolution {
        standard,
        values,
        prior_weight: stage.lambda,
        weight_reason: reason,
        relative_error_pct: 100.0 * stage.fit.sqrt(),
        unconstrained_error_pct: unconstrained,
        best_consistent_error_pct: best,
        bodies,
        drive_divergence,
        undetermined,
        active_bounds,
        warnings: pb.warnings.clone(),
        notes: pb.notes.clone(),
        newton_steps: steps,
        std_per_sigma,
    })
}

/// The standard parameters of the solution `x`: the model's, the known ones as given, those
/// outside the torque model zero, the solved ones from `x`.
fn standard_of(model: &Model, pm: &ParameterModel, pb: &Problem, x: &[f64]) -> Vec<f64> {
    let mut standard = model.standard_parameters();
    for (c, v) in pm.known() {
        standard[*c] = *v;
    }
    for &c in pm.outside() {
        standard[c] = 0.0;
    }
    for (k, c) in pb.carriers.iter().enumerate() {
        if let Carrier::Standard(s) = *c {
            standard[s] = x[k];
        }
    }
    standard
}

/// Each solved body: its mass, centre of mass, consistency margin and divergence from the
/// prior; an error when one is not physical.
fn body_reports(model: &Model, pb: &Problem, x: &[f64]) -> Result<Vec<BodyReport>> {
    let divergence = pb.body_divergence(x);
    let bodies: Vec<BodyReport> = pb
        .body_params(x)
        .iter()
        .zip(&divergence)
        .map(|((j, p), d)| {
            let b = BodyInertia::from_khalil(p);
            let com = if b.mass > 0.0 { [p[6] / p[9], p[7] / p[9], p[8] / p[9]] } else { [0.0; 3] };
            BodyReport { joint: j + 1, name: model.joint(*j).name.clone(), mass: p[9], com, margin: b.consistency_margin(), divergence: *d }
        })
        .collect();
    if let Some(b) = bodies.iter().find(|b| !(b.margin > 0.0)) {
        return Err(Error::numerical(format!("the consistent solve returned body {} (`{}`) with pseudo-inertia eigenvalue {:.3e}: not physical", b.joint, b.name, b.margin)));
    }
    Ok(bodies)
}

