//! The candidates of a selection: the incumbent (the rules' setting, or the config's), the
//! rules' settings scaled, each observed on the estimation (and validation) experiments; the
//! candidates that share a low-pass observed from the same states and full-rate series,
//! computed once for the whole selection ([`Prepared`]).

use super::Incumbent;
use crate::error::{Error, Result};
use crate::identification::config::{IdentifyOptions, Processing};
use crate::identification::delay::{self, DelayScan};
use crate::identification::log::Log;
use crate::identification::observation::{observe_prepared, Observation, Prepared as PreparedLog};
use crate::identification::settle::{decimation_target, settle, Choice, Settled};
use crate::model::Model;
use crate::parameters::ParameterModel;
use crate::signal::PositionSpectrum;

/// The rules' candidates as multiples of their `(low-pass cut-off, decimation filter
/// cut-off)`; an infinite second multiple: a decimation that only thins the rows (its filter
/// at 4 times the low-pass cut-off). Measured on the defaults corpus (NOTES.md). `(1/2, 1/4)`
/// came with the decimation filter's transient left out as rows after it: heavy decimations
/// then gained most (the 2-joint arm at 0.1 Hz went from 2.28 to 1.09 times the best hand
/// setting's error, whose decimation filter sat at a quarter of the rules').
const MULTIPLES: [(f64, f64); 7] = [(1.0, 1.0), (1.0, 0.5), (2.0, 1.0), (0.5, 0.5), (0.5, 1.0), (0.25, f64::INFINITY), (0.5, 0.25)];

/// The derived dead band's shares of the peak speed scored beside the rules' 2 % when a
/// Coulomb term is identified and the config leaves the dead band out, at the rules' cut-off
/// and decimation and at the ones the first round keeps ([`dead_bands`]). On the defaults corpus the best hand
/// setting had a dead band of 5 % on 6 of 22 cases and 1 % on 3; with both candidates the
/// quantised EMPS went from 3.2 to 1.1 times the best hand setting's error. The 1 % candidate
/// is rarely kept, but its processing is one of the score's yardsticks: without it the
/// quantised EMPS was 2.7 times (NOTES.md).
const DEAD_BANDS: [f64; 2] = [0.01, 0.05];

/// A candidate observed: its processing of each experiment, its observations.
pub(super) struct Observed {
    pub multiples: Option<(f64, f64)>,
    pub ps: Vec<Processing>,
    pub obs: Observation,
    pub delay: Option<DelayScan>,
    pub validation: Option<Observation>,
    /// The rules' choices per experiment, with their reasons.
    pub rules: Vec<Vec<Choice>>,
}

impl Observed {
    /// Whether two candidates process every experiment alike: the same cut-off, decimation
    /// and dead band of every joint.
    pub fn processes_alike(&self, other: &Observed) -> bool {
        let alike = |a: &Settled, b: &Settled| a.lowpass_cutoff == b.lowpass_cutoff && a.decimate == b.decimate && a.min_velocity == b.min_velocity;
        self.obs.experiments.len() == other.obs.experiments.len() && self.obs.experiments.iter().zip(&other.obs.experiments).all(|(a, b)| alike(&a.settled, &b.settled))
    }
}

/// The rules' settings of each experiment, and the most decimation that keeps 20 rows per
/// parameter.
fn rules_of(p: &Processing, logs: &[Log], pm: &ParameterModel) -> Result<Vec<(Settled, usize)>> {
    logs.iter().map(|l| Ok((settle(p, l, pm.has_coulomb(), pm.len())?, l.q.len() * l.len() / (20 * pm.len().max(1))))).collect()
}

/// A candidate's processing of each experiment: the rules' settings there scaled by its
/// multiples (a setting the config gives stays as given).
fn scaled(p: &Processing, rules: &[(Settled, usize)], m: (f64, f64)) -> Vec<Processing> {
    rules
        .iter()
        .map(|(st, by_rows)| {
            let fs = 1.0 / st.dt;
            let fc = (m.0 * st.lowpass_cutoff).min(0.4 * fs);
            let f_d = if m.1.is_finite() { m.1 * decimation_target(st.excitation_hz, st.noise_limited_hz) } else { 4.0 * fc };
            let r = ((0.4 * fs / f_d).floor() as usize).clamp(1, (*by_rows).max(1));
            Processing { lowpass_cutoff: Some(p.lowpass_cutoff.unwrap_or(fc)), decimate: Some(p.decimate.unwrap_or(r)), ..p.clone() }
        })
        .collect()
}

/// Within the motion: a cut-off below twice its band, or a decimation filter's below 1.5 times.
fn into_motion(rules: &[(Settled, usize)], ps: &[Processing]) -> bool {
    rules.iter().zip(ps).any(|((st, _), q)| {
        let (fc, r) = (q.lowpass_cutoff.expect("a cut-off"), q.decimate.expect("a decimation"));
        fc < 2.0 * st.excitation_hz || (r > 1 && 0.4 / (st.dt * r as f64) < 1.5 * st.excitation_hz)
    })
}

/// Whether two candidates process every experiment alike.
fn same_setting(a: &[Processing], b: &[Processing]) -> bool {
    a.iter().zip(b).all(|(a, b)| a.lowpass_cutoff == b.lowpass_cutoff && a.decimate == b.decimate && a.dead_band_fraction == b.dead_band_fraction)
}

/// What every candidate is derived from: the rules' settings of each experiment, the
/// processing with the settings to derive left out, the experiments' spectra.
pub(super) struct Context {
    free: Processing,
    rules: Vec<(Settled, usize)>,
    spectra: Vec<Vec<PositionSpectrum>>,
    vspectra: Vec<Vec<PositionSpectrum>>,
}

impl Context {
    pub fn new(pm: &ParameterModel, logs: &[Log], validation: &[Log], p: &Processing, incumbent: Incumbent) -> Result<Context> {
        let unset = Processing { lowpass_cutoff: None, decimate: None, ..p.clone() };
        let rules = rules_of(if incumbent == Incumbent::Config { &unset } else { p }, logs, pm)?;
        let free = if incumbent == Incumbent::Config { unset } else { p.clone() };
        let spectra = rules.iter().map(|(st, _)| st.spectra.clone()).collect();
        let vspectra = validation.iter().map(|l| crate::identification::settle::spectra(p, l)).collect();
        Ok(Context { free, rules, spectra, vspectra })
    }
}

/// A candidate: its multiples of the rules' settings (none: the config's), its processing of
/// each experiment.
pub(super) type Listed = (Option<(f64, f64)>, Vec<Processing>);

/// The first round's processings: the incumbent first, then the rules' scaled ones that
/// differ from those before and keep out of the motion.
pub(super) fn settings(ctx: &Context, p: &Processing, incumbent: Incumbent) -> Vec<Listed> {
    let mut out: Vec<Listed> = Vec::new();
    if incumbent == Incumbent::Config {
        out.push((None, ctx.rules.iter().map(|_| p.clone()).collect()));
    }
    for m in MULTIPLES {
        let ps = scaled(&ctx.free, &ctx.rules, m);
        if !out.iter().any(|(_, q)| same_setting(q, &ps)) && (out.is_empty() || !into_motion(&ctx.rules, &ps)) {
            out.push((Some(m), ps));
        }
    }
    out
}

/// Whether a second round scores the dead bands: the rules' incumbent, a Coulomb term, and
/// the dead band left to derive.
pub(super) fn scores_dead_bands(p: &Processing, incumbent: Incumbent, coulomb: bool) -> bool {
    incumbent == Incumbent::Rules && coulomb && p.min_velocity.is_none() && p.dead_band_fraction.is_none()
}

/// Second-round processings: the setting of multiples `at` (the rules', and the one the first
/// round keeps) with the dead bands of [`DEAD_BANDS`].
pub(super) fn dead_bands(ctx: &Context, at: (f64, f64)) -> Vec<Listed> {
    DEAD_BANDS.iter().map(|&share| (Some(at), scaled(&ctx.free, &ctx.rules, at).into_iter().map(|q| Processing { dead_band_fraction: Some(share), ..q }).collect())).collect()
}

/// The states and full-rate series of the low-passes observed so far, per estimation and
/// validation experiment: the second round's dead bands share the first round's (about
/// three quarters of a candidate's cost). The second round needs the incumbent's low-pass
/// and the one the first round keeps, so the incumbent's series are held and the others'
/// buffers handed on to the next low-pass ([`Prepared::recycle_for`]): fresh pages cost
/// the kernel's zeroing, a fifth of the selection's CPU time with every low-pass held (the
/// real TX40 log's four: 244 MB). Held only while they fit in `processing.series_memory_mib`
/// together; beyond, a low-pass's series are let go once observed. A low-pass let go is
/// computed again if the second round needs it.
#[derive(Default)]
pub(super) struct Prepared<'l> {
    /// Per low-pass: its key (each experiment's cut-off and `hold_midpoint`), its experiments'.
    lowpasses: Vec<(Vec<(Option<f64>, bool)>, Vec<Option<PreparedLog<'l>>>, Vec<Option<PreparedLog<'l>>>)>,
    /// Series buffers let go, for the next low-pass to fill.
    spare: Vec<Vec<f64>>,
}

impl<'l> Prepared<'l> {
    /// The entry of a candidate's low-pass, made empty when new.
    fn entry(&mut self, ps: &[Processing], experiments: usize, validations: usize) -> usize {
        let key = lowpass_key(ps);
        match self.lowpasses.iter().position(|(k, _, _)| *k == key) {
            Some(i) => i,
            None => {
                self.lowpasses.push((key, (0..experiments).map(|_| None).collect(), (0..validations).map(|_| None).collect()));
                self.lowpasses.len() - 1
            }
        }
    }
    /// When entry `i` is to be computed (it holds no series), the series of every low-pass
    /// but the incumbent's (the first) let go, their buffers kept for `i` to fill.
    fn recycle_for(&mut self, i: usize) {
        let (_, e, v) = &self.lowpasses[i];
        if e.iter().chain(v).all(|x| x.as_ref().is_some_and(PreparedLog::has_series)) {
            return;
        }
        for (_, e, v) in self.lowpasses.iter_mut().enumerate().filter(|(k, _)| *k != 0 && *k != i).map(|(_, l)| l) {
            self.spare.extend(e.iter_mut().chain(v.iter_mut()).flatten().filter_map(PreparedLog::take_series));
        }
    }
    /// Lets go of entry `i`'s series when all together are above `budget` bytes.
    fn trim(&mut self, i: usize, budget: usize) {
        let bytes = |v: &[Option<PreparedLog>]| v.iter().flatten().map(PreparedLog::series_bytes).sum::<usize>();
        let total: usize = self.lowpasses.iter().map(|(_, e, v)| bytes(e) + bytes(v)).sum();
        if total > budget {
            let (_, e, v) = &mut self.lowpasses[i];
            e.iter_mut().chain(v.iter_mut()).flatten().for_each(PreparedLog::drop_series);
        }
    }
}

/// What the states and full-rate series of a processing depend on beyond the log: each
/// experiment's low-pass cut-off and `hold_midpoint` (the rest is shared by all candidates).
fn lowpass_key(ps: &[Processing]) -> Vec<(Option<f64>, bool)> {
    ps.iter().map(|p| (p.lowpass_cutoff, p.hold_midpoint)).collect()
}

/// Several candidates' observations of `logs` (one processing per log and candidate; all with
/// the same low-pass, whose states and series `prepared` holds per log), each stack with its
/// torque delay applied.
#[allow(clippy::too_many_arguments)]
fn observe_group<'l>(model: &Model, pm: &ParameterModel, logs: &'l [Log], spectra: &[Vec<PositionSpectrum>], ps: &[&Vec<Processing>], opts: &IdentifyOptions, prepared: &mut [Option<PreparedLog<'l>>], spare: &mut Vec<Vec<f64>>) -> Result<Vec<Result<(Observation, Option<DelayScan>)>>> {
    let mut parts: Vec<Vec<Result<Observation>>> = ps.iter().map(|_| Vec::new()).collect();
    for (e, log) in logs.iter().enumerate() {
        let each: Vec<Processing> = ps.iter().map(|p| p[e].clone()).collect();
        for (c, o) in observe_prepared(model, pm, log, &each, &spectra[e], &mut prepared[e], spare)?.into_iter().enumerate() {
            parts[c].push(o);
        }
    }
    let shortest = logs.iter().map(|l| l.t[l.len() - 1] - l.t[0]).fold(f64::INFINITY, f64::min);
    Ok(parts
        .into_iter()
        .zip(ps)
        .map(|(part, p)| {
            let mut obs = Observation::stack(part.into_iter().collect::<Result<Vec<_>>>()?);
            if obs.w.dense().is_none() {
                return Err(Error::setting("processing.select", "the observation matrix W is above processing.observation_memory_mib, and the selection fits on held-back rows of W"));
            }
            let scan = delay::align(&mut obs, &p[0], &opts.estimation, shortest)?;
            Ok((obs, scan))
        })
        .collect())
}

/// The validation experiments as candidates process them: the first estimation experiment's
/// cut-off and decimation, no torque delay (the cross-validation applies the estimation's).
fn validation_processing(ps: &[&Vec<Processing>], experiments: usize) -> Vec<Vec<Processing>> {
    ps.iter().map(|p| vec![Processing { torque_delay: None, ..p[0].clone() }; experiments]).collect()
}

/// The candidates of `list` observed, and those that could not be and why; none when the
/// incumbent (`list`'s first, when `incumbent_first`) has a `W` too large to hold.
#[allow(clippy::too_many_arguments)]
pub(super) fn observe<'l>(model: &Model, pm: &ParameterModel, logs: &'l [Log], validation: &'l [Log], opts: &IdentifyOptions, ctx: &Context, prepared: &mut Prepared<'l>, list: &[Listed], incumbent_first: bool) -> Result<Option<(Vec<Observed>, Vec<String>)>> {
    let mut slots: Vec<Option<Observed>> = list.iter().map(|_| None).collect();
    let mut refused = Vec::new();
    for group in groups(list) {
        let ps: Vec<&Vec<Processing>> = group.iter().map(|&c| &list[c].1).collect();
        let i = prepared.entry(&list[group[0]].1, logs.len(), validation.len());
        prepared.recycle_for(i);
        let Prepared { lowpasses, spare } = &mut *prepared;
        let est = observe_group(model, pm, logs, &ctx.spectra, &ps, opts, &mut lowpasses[i].1, spare)?;
        let val: Vec<Option<Result<(Observation, Option<DelayScan>)>>> =
            if validation.is_empty() { group.iter().map(|_| None).collect() } else { observe_group(model, pm, validation, &ctx.vspectra, &validation_processing(&ps, validation.len()).iter().collect::<Vec<_>>(), opts, &mut lowpasses[i].2, spare)?.into_iter().map(Some).collect() };
        prepared.trim(i, opts.processing.series_memory_mib << 20);
        for ((r, v), &c) in est.into_iter().zip(val).zip(&group) {
            match (r, v.transpose()) {
                (Ok((obs, delay)), Ok(v)) => slots[c] = Some(Observed { multiples: list[c].0, ps: list[c].1.clone(), obs, delay, validation: v.map(|(o, _)| o), rules: ctx.rules.iter().map(|(st, _)| st.choices.clone()).collect() }),
                (Err(e), _) | (_, Err(e)) if c == 0 && incumbent_first => {
                    // The incumbent: W too large to hold (no selection), or its error.
                    return if matches!(&e, Error::Setting { key, .. } if key == "processing.select") { Ok(None) } else { Err(e) };
                }
                (Err(e), _) | (_, Err(e)) => refused.push(format!("{}: {e}", label(list[c].0))),
            }
        }
    }
    Ok(Some((slots.into_iter().flatten().collect(), refused)))
}

/// The candidates that share their low-pass in every experiment ([`lowpass_key`]): the
/// first candidate's group first, the others by their number of candidates, so that the
/// low-pass the first round most likely keeps (on the defaults corpus, the one with the most
/// candidates when not the incumbent's) is the last observed, its series still held for the
/// second round ([`Prepared`]). The order changes no result.
fn groups(list: &[Listed]) -> Vec<Vec<usize>> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (c, (_, ps)) in list.iter().enumerate() {
        match groups.iter_mut().find(|g| lowpass_key(&list[g[0]].1) == lowpass_key(ps)) {
            Some(g) => g.push(c),
            None => groups.push(vec![c]),
        }
    }
    if let Some(rest) = groups.get_mut(1..) {
        rest.sort_by_key(Vec::len);
    }
    groups
}

fn label(m: Option<(f64, f64)>) -> String {
    m.map_or("the config's setting".into(), |(a, b)| format!("{a} x the rules' cut-off, {b} x their decimation filter's"))
}
