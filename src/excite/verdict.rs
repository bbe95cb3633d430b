//! What a design can be trusted for, told apart from what the criterion says: the
//! column-equilibrated `cond` is blind to amplitude (a joint that may move 1e-6 rad still gives
//! unit columns, 11.9 on the TX40), so the degenerate case is decided on the predicted `%sigma`
//! of the parameters that carry the robot's dynamics; and a design whose starts an iteration
//! cap or the safety time limit ended is said to be one.

use super::{Criterion, ExciteOptions, Figures, Start};
use crate::base::format_sig;
use crate::error::{Error, Result};
use crate::model::Model;

/// A parameter whose predicted `sigma` exceeds this multiple of its value cannot be
/// identified from the design at the stated noise, whatever the noise's exact level.
const REFUSE_SIGMA_RATIO: f64 = 100.0;
/// Above this multiple (`sigma` larger than the value) the design is warned about.
const WARN_SIGMA_RATIO: f64 = 1.0;
/// A `cond` design above this fraction of the best random series' is said to be one (the
/// TX40's converged designs reach 0.37-0.40).
const GOOD_RATIO: f64 = 0.4;
/// Within this fraction of the best random series the design is "not clearly better".
const CLEARLY_BETTER: f64 = 0.05;

/// The kind of a base parameter by its name (`ZZ1R`, `MX2`, `Fv3`): inertias (`XX`..`ZZ`, `Ia`),
/// first moments, masses and each drive term compare only among themselves.
fn kind(name: &str) -> &str {
    let head = &name[..name.find(|c: char| c.is_ascii_digit()).unwrap_or(name.len())];
    match head {
        "XX" | "XY" | "XZ" | "YY" | "YZ" | "ZZ" | "Ia" => "inertia",
        "MX" | "MY" | "MZ" => "moment",
        other => other,
    }
}

/// The main parameters: those whose model value is at least a tenth of the largest of their
/// kind (the ones that carry the dynamics; a product of inertia of 3e-6 kg m^2 is not one).
fn main_parameters(names: &[String], values: &[f64]) -> Vec<usize> {
    let largest = |k: &str| names.iter().zip(values).filter(|(n, _)| kind(n) == k).map(|(_, v)| v.abs()).fold(0.0, f64::max);
    (0..names.len()).filter(|&i| values[i] != 0.0 && values[i].abs() >= 0.1 * largest(kind(&names[i]))).collect()
}

/// The main parameters whose predicted `sigma / |value|` exceeds `ratio`, worst first.
fn unidentified(names: &[String], values: &[f64], f: &Figures, ratio: f64) -> Vec<(String, f64)> {
    let mut out: Vec<(String, f64)> = main_parameters(names, values)
        .into_iter()
        .filter_map(|i| f.percent_sigma[i].map(|p| (names[i].clone(), p / 100.0)))
        .filter(|(_, r)| !(*r <= ratio))
        .collect();
    out.sort_by(|a, b| b.1.total_cmp(&a.1));
    out
}

/// The joint whose limits leave it the least motion at the fundamental `wf`: the smallest of
/// half its position range, `qd_max / wf` and `qdd_max / wf^2`, with the limit that sets it.
fn tightest_joint(model: &Model, wf: f64) -> (String, f64, &'static str, &'static str) {
    model
        .joints()
        .iter()
        .map(|j| {
            let l = j.limits;
            let options = [((l.q_max - l.q_min) / 2.0, "position range"), (l.qd_max / wf, "velocity limit"), (l.qdd_max / (wf * wf), "acceleration limit")];
            let (a, what) = options.into_iter().filter(|(a, _)| !a.is_nan()).min_by(|x, y| x.0.total_cmp(&y.0)).unwrap_or((f64::INFINITY, "limits"));
            let unit = if j.kind == crate::model::JointType::Prismatic { "m" } else { "rad" };
            (j.name.clone(), a, what, unit)
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("a joint")
}

fn listed(v: &[(String, f64)]) -> String {
    v.iter().take(6).map(|(n, r)| format!("{n} ({}x)", format_sig(*r, 3))).collect::<Vec<_>>().join(", ")
}

/// Refuse a design from which the main parameters cannot be identified: a rank-deficient
/// regressor (`cond` beyond 1e6), or a main parameter whose predicted `sigma` is more than
/// [`REFUSE_SIGMA_RATIO`] times its value. Else the warnings a user must read.
pub fn judge(model: &Model, o: &ExciteOptions, wf: f64, names: &[String], values: &[f64], f: &Figures, random_best: &Figures, starts: &[Start]) -> Result<Vec<String>> {
    let (joint, room, what, unit) = tightest_joint(model, wf);
    let room_text = format!("joint {joint}'s {what} allows a motion of about {} {unit} at the period {} s", format_sig(room, 4), o.period);
    if !(f.cond < 1e6) {
        return Err(Error::numerical(format!("no exciting trajectory within the limits: the best base regressor has condition number {:.3e}; {room_text}", f.cond)));
    }
    let lost = unidentified(names, values, f, REFUSE_SIGMA_RATIO);
    if !lost.is_empty() {
        return Err(Error::numerical(format!(
            "no exciting trajectory within the limits identifies {}: their predicted sigma (torque noise {} N m) is this many times their values, although the column-scaled cond is {:.4}; {room_text}",
            listed(&lost),
            o.noise,
            f.cond
        )));
    }
    let mut warnings = Vec::new();
    let weak = unidentified(names, values, f, WARN_SIGMA_RATIO);
    if !weak.is_empty() {
        warnings.push(format!("at torque noise {} N m the design leaves the predicted sigma of main parameters larger than their values: {}", o.noise, listed(&weak)));
    }
    warnings.extend(budget_warning(o, starts));
    let b = names.len().max(1) as f64;
    let not_better = match o.criterion {
        Criterion::Cond => f.cond > (1.0 - CLEARLY_BETTER) * random_best.cond,
        // ln det per parameter: the geometric mean of the sigmas shrinks by less than 5 %.
        Criterion::Logdet => (f.logdet - random_best.logdet) / b < 2.0 * -(1.0 - CLEARLY_BETTER).ln(),
        Criterion::Birdy => f.birdy > (1.0 - CLEARLY_BETTER) * random_best.birdy,
    };
    if not_better {
        warnings.push(format!(
            "the design is not clearly better than the best of {} random series (cond {:.4} against {:.4}, ln det {:.4} against {:.4})",
            o.random, f.cond, random_best.cond, f.logdet, random_best.logdet
        ));
    } else if o.criterion == Criterion::Cond && f.cond > GOOD_RATIO * random_best.cond {
        warnings.push(format!(
            "the design's cond {:.4} is {:.3} of the best random series' {:.4}, not within {GOOD_RATIO} of it as a converged design usually is: more --evaluations or another --seed may find a better one",
            f.cond,
            f.cond / random_best.cond,
            random_best.cond
        ));
    }
    Ok(warnings)
}

/// The starts that ended before the optimiser converged, by what ended them, with how far
/// they were from converging.
fn budget_warning(o: &ExciteOptions, starts: &[Start]) -> Option<String> {
    let cut: Vec<&Start> = starts.iter().filter(|s| !s.converged).collect();
    if cut.is_empty() {
        return None;
    }
    let count = |what: &str| cut.iter().filter(|s| s.stopped_by == what).count();
    let (timed, capped, failed) = (count("safety time limit"), count("iteration cap"), count("failed"));
    let spent = count("evaluation budget");
    // A start the evaluation budget ended mid-solve has no residual (NaN).
    let worst = cut.iter().map(|s| s.fixed_point_residual).filter(|r| r.is_finite()).fold(f64::NAN, f64::max);
    let mut causes = Vec::new();
    if timed > 0 {
        causes.push(format!("{timed} by the safety time limit of {} s, so the design depends on this machine's speed and load", o.max_seconds.unwrap_or(f64::NAN)));
    }
    if capped > 0 {
        causes.push(format!("{capped} by the iteration cap ({} outer x {} inner per stage; a count, so the design is reproducible, and --iterations raises it)", o.outer_iterations, o.inner_iterations));
    }
    if spent > 0 {
        causes.push(format!("{spent} by the evaluation budget ({} per start; a count, so the design is reproducible, and --evaluations raises it)", o.evaluations));
    }
    if failed > 0 {
        causes.push(format!("{failed} by a failure of the optimiser"));
    }
    let residual = if worst.is_nan() {
        String::new()
    } else {
        format!(" (fixed-point residual up to {worst:.2e} against the tolerance {:.0e})", super::solver::EPSILON_TOLERANCE)
    };
    Some(format!(
        "{} of {} optimiser starts ended before converging ({}): that, not convergence, decided where they stopped{residual}",
        cut.len(),
        starts.len(),
        causes.join("; "),
    ))
}
