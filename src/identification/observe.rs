//! The observe stage: the logs filtered, differentiated and decimated into the stacked
//! observation `W`, `Y` (paper eq. 6-7), under the settings the selection chose (or the
//! config's, audited when the rules doubt them), its torque delay applied.

use super::config::{Derivatives, IdentifyOptions, Processing, TorqueDelay};
use super::delay::{self, DelayScan};
use super::log::Log;
use super::observation::{build_observation, estimate_in_blocks};
use super::{select, settle, Observation};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::parameters::ParameterModel;

/// Whether the rules doubt a cut-off or decimation the config gives, on some experiment.
pub(super) fn has_concerns(pm: &ParameterModel, logs: &[Log], p: &Processing) -> Result<bool> {
    for l in logs {
        if !settle::concerns(p, &settle::settle(p, l, pm.has_coulomb(), pm.len())?).is_empty() {
            return Ok(true);
        }
    }
    Ok(false)
}

/// The observation of the experiments with its torque delay applied: under the chosen
/// candidate's processing when settings are left to derive, else as configured.
pub(super) fn observe_aligned(model: &Model, pm: &ParameterModel, logs: &[Log], validation: &[Log], opts: &IdentifyOptions) -> Result<(Observation, Option<DelayScan>, Option<select::Selection>)> {
    if logs.is_empty() {
        return Err(Error::setting("data", "no experiment to identify from"));
    }
    let p = &opts.processing;
    // The selection scores IDIM-LS estimates by their held-back predictions; IDIM-IV and
    // DIDIM's estimates are others (on BIRDy's protocol IDIM-IV kept the rules' settings, or
    // did as well on them, at 1.6 times the cost): the rules' settings stand for them.
    let least_squares = opts.refinement.method == super::refine::Method::Ls;
    let incumbent = if !least_squares {
        None
    } else if select::applies(p) {
        Some(select::Incumbent::Rules)
    } else if p.select && p.derivatives != Derivatives::Logged && has_concerns(pm, logs, p)? {
        // Settings the config gives that the rules doubt: audited by the same scores.
        Some(select::Incumbent::Config)
    } else {
        None
    };
    if let Some(incumbent) = incumbent {
        if let Some((obs, delay, selection)) = select::select(model, pm, logs, validation, opts, incumbent)? {
            check_torque(&obs)?;
            return Ok((obs, delay, Some(selection)));
        }
    }
    let mut obs = observe(model, pm, logs, &opts.processing)?;
    check_torque(&obs)?;
    let shortest = logs.iter().map(|l| l.t[l.len() - 1] - l.t[0]).fold(f64::INFINITY, f64::min);
    let delay = delay::align(&mut obs, &opts.processing, &opts.estimation, shortest)?;
    Ok((obs, delay, None))
}


/// `W chi` of each of `values` on every row of a stacked observation, by a pass over each
/// experiment's log ([`estimate_in_blocks`]).
pub(super) fn estimates_in_blocks(model: &Model, pm: &ParameterModel, logs: &[Log], p: &Processing, obs: &Observation, values: &[&[f64]]) -> Result<Vec<Vec<f64>>> {
    let mut out = vec![Vec::with_capacity(obs.y.len()); values.len()];
    for (e, (log, x)) in logs.iter().zip(&obs.experiments).enumerate() {
        let rows = obs.experiment_rows(e);
        for (o, part) in out.iter_mut().zip(estimate_in_blocks(model, pm, log, p, x, &obs.used[rows], values)?) {
            o.extend(part);
        }
    }
    Ok(out)
}


/// A zero torque on every row used leaves the relative error undefined (and nothing to fit).
pub(super) fn check_torque(obs: &Observation) -> Result<()> {
    if obs.y.norm() == 0.0 {
        let names: Vec<&str> = obs.experiments.iter().map(|x| x.name.as_str()).collect();
        return Err(Error::data(names.join(", "), "the torque is zero on every row used: there is nothing to identify and the relative error is undefined"));
    }
    Ok(())
}

/// The stacked observation of several logs (each with its own name).
pub(super) fn observe(model: &Model, pm: &ParameterModel, logs: &[Log], processing: &Processing) -> Result<Observation> {
    if logs.is_empty() {
        return Err(Error::setting("data", "no experiment to identify from"));
    }
    let mut parts = logs.iter().map(|l| build_observation(model, pm, l, processing)).collect::<Result<Vec<_>>>()?;
    if parts.iter().any(|o| o.w.dense().is_none()) {
        // The held parts are factored into the stack: their Y must carry the delay first
        // (a factored part's does already; "auto" was refused when it was built).
        if let Some(TorqueDelay::Seconds(d)) = processing.torque_delay {
            for o in parts.iter_mut().filter(|o| o.w.dense().is_some()) {
                delay::delay_y(o, d);
            }
        }
    }
    Ok(Observation::stack(parts))
}
