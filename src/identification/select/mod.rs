//! Settings chosen by how well they predict ([`select`]): when the config leaves the low-pass
//! cut-off or the decimation out, a few candidates around the rules' settings
//! ([`super::settle`]) are observed, each fitted with contiguous spans of the estimation
//! data held back in turn (or on all of it, then scored on the `[[validate]]` experiments),
//! and the one whose estimates predict the held-back data best is kept. The same scores
//! audit settings the config gives when the rules see a concern with them ([`Incumbent`]).
//!
//! The held-back rows are scored as *every* candidate processes them, not only as the
//! candidate itself does: judged on its own processing, a candidate wins by construction (its
//! estimate is the best predictor of exactly that filtering of `W` and `Y`; on closed-loop
//! logs with encoder noise, a noisy regressor's shrunken estimate predicts its own noisy rows
//! best: NOTES.md, "Settings chosen by validation"). A candidate's score is the geometric
//! mean, over the candidates' processings of the held-back rows, of its relative error there
//! divided by the best candidate's on the same rows: 1 for a candidate that is best whoever
//! processes the data.

mod candidates;
mod score;

use super::config::{Derivatives, IdentifyOptions, Processing};
use super::delay::DelayScan;
use super::log::Log;
use super::observation::Observation;
use super::settle::Choice;
use crate::error::Result;
use crate::model::Model;
use crate::parameters::ParameterModel;
use candidates::Observed;

/// Contiguous spans of each estimation experiment held back in turn.
pub const FOLDS: usize = 5;
/// The incumbent is kept unless another candidate's score is below `1 / KEEP` of its.
pub const KEEP: f64 = 1.03;
/// A setting of the config scoring this many times the best candidate is warned about.
pub const WARN_ABOVE: f64 = 1.25;

/// Whose setting is the first candidate, kept unless another predicts clearly better.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Incumbent {
    /// The rules' (the config leaves the settings out): the best candidate is kept.
    Rules,
    /// The config's (an audit): always kept; a warning when another predicts much better.
    Config,
}

/// One candidate setting and how it scored.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Candidate {
    /// Its multiples of the rules' low-pass cut-off and decimation filter cut-off (the
    /// decimation's: infinite when it only thins the rows); none for the config's setting.
    pub multiples: Option<(f64, f64)>,
    /// Per estimation experiment: the low-pass cut-off [Hz] and the decimation factor.
    pub lowpass_cutoff_hz: Vec<f64>,
    pub decimate: Vec<usize>,
    /// The derived dead band's share of each joint's peak speed, when this candidate scores
    /// one other than the default's ([`super::dead_band::DEAD_BAND_FRACTION`]); a joint
    /// whose low-pass smears more into its rests gets that ([`super::dead_band`]).
    pub dead_band_fraction: Option<f64>,
    /// Relative error [%] of its held-back predictions on each candidate's processing of the
    /// held-back rows, in candidate order.
    pub held_out_pct: Vec<f64>,
    /// The geometric mean over those processings of its error relative to the best
    /// candidate's there (1: the best on every processing).
    pub score: f64,
}

impl Candidate {
    /// As shown: whose setting, and its multiples.
    pub fn label(&self) -> String {
        label(self.multiples, self.dead_band_fraction)
    }
}

/// A candidate as shown: whose setting, its multiples (none: the config's), its dead band's
/// share when scored.
fn label(multiples: Option<(f64, f64)>, dead_band_fraction: Option<f64>) -> String {
    let setting = match multiples {
        None => "the config's".into(),
        Some((1.0, 1.0)) => "the rules'".into(),
        Some((a, b)) => format!("{a} x cut-off, {b} x f_d"),
    };
    match dead_band_fraction {
        Some(f) => format!("{setting}, dead band {} %", 100.0 * f),
        None => setting,
    }
}

/// The selection: the candidates, which was kept and why, on what data.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Selection {
    pub incumbent: Incumbent,
    pub candidates: Vec<Candidate>,
    pub chosen: usize,
    pub reason: String,
    /// What was held back.
    pub held_out: String,
    /// Candidates that could not be observed, and why.
    pub refused: Vec<String>,
    /// An audit's finding: the config's setting predicts much worse than a candidate.
    pub warning: Option<String>,
}

/// Whether a selection runs: a cut-off or decimation is left to derive, the positions are
/// filtered, and `processing.select` asks for it.
pub fn applies(p: &Processing) -> bool {
    p.select && (p.lowpass_cutoff.is_none() || p.decimate.is_none()) && p.derivatives != Derivatives::Logged
}

/// Choose the processing among the candidates: the kept candidate's observation (its delay
/// applied) and the selection; none when `W` is too large to hold (the rules' settings
/// then stand). `validation`: experiments to score on instead of held-back spans.
pub fn select(model: &Model, pm: &ParameterModel, logs: &[Log], validation: &[Log], opts: &IdentifyOptions, incumbent: Incumbent) -> Result<Option<(Observation, Option<DelayScan>, Selection)>> {
    let p = &opts.processing;
    let ctx = candidates::Context::new(pm, logs, validation, p, incumbent)?;
    let mut prepared = candidates::Prepared::default();
    let Some((mut observed, mut refused)) = candidates::observe(model, pm, logs, validation, opts, &ctx, &mut prepared, &candidates::settings(&ctx, p, incumbent), true)? else { return Ok(None) };
    let mut scores = score::Scores::new(&observed, validation.is_empty(), p.threads);
    if candidates::scores_dead_bands(p, incumbent, pm.has_coulomb()) {
        // The second round: the dead bands at the rules' cut-off and decimation, and at the
        // ones the first round keeps.
        let at = observed[keeps(&consensus(&scores.held, &dead_band_weights(&observed)))].multiples.unwrap_or((1.0, 1.0));
        let mut list = candidates::dead_bands(&ctx, (1.0, 1.0));
        if at != (1.0, 1.0) {
            list.extend(candidates::dead_bands(&ctx, at));
        }
        if let Some((more, why)) = candidates::observe(model, pm, logs, validation, opts, &ctx, &mut prepared, &list, false)? {
            refused.extend(why);
            for o in more {
                // A dead band the low-pass's smear sets on every joint whatever the share: the
                // same processing again, whose rows would count twice in the scores.
                let shown = |x: &Observed| label(x.multiples, x.ps[0].dead_band_fraction);
                match observed.iter().find(|x| x.processes_alike(&o)) {
                    Some(x) => refused.push(format!("{}: not scored, the same processing as {} (the low-pass's smear sets each joint's dead band)", shown(&o), shown(x))),
                    None => observed.push(o),
                }
            }
            scores.extend(&observed);
        }
    }
    Ok(Some(finish(p, observed, &scores.held, refused, validation.is_empty(), incumbent)))
}

/// The best-scoring candidate.
fn best_of(scores: &[f64]) -> usize {
    (0..scores.len()).min_by(|a, b| scores[*a].total_cmp(&scores[*b])).expect("the incumbent")
}

/// Whether the rules' incumbent, scoring `s0`, stands against the best score `sb`: unless the
/// best scores below `1 / KEEP` of it.
fn incumbent_stands(s0: f64, sb: f64) -> bool {
    s0 <= KEEP * sb
}

/// The candidate the rules' incumbent (the first) gives way to, or the incumbent.
fn keeps(scores: &[f64]) -> usize {
    let best = best_of(scores);
    if incumbent_stands(scores[0], scores[best]) { 0 } else { best }
}

/// Each candidate's score: the geometric mean over the processings of its error relative to
/// the best candidate's there, each dead band's processings weighing as much in all as
/// another's (`weights`, [`dead_band_weights`]).
fn consensus(held: &[Vec<f64>], weights: &[f64]) -> Vec<f64> {
    let n = held.len();
    let best_on: Vec<f64> = (0..n).map(|y| (0..n).map(|c| held[c][y]).filter(|v| v.is_finite()).fold(f64::INFINITY, f64::min)).collect();
    (0..n)
        .map(|c| {
            let on: Vec<usize> = (0..n).filter(|&y| held[c][y].is_finite() && best_on[y] > 0.0).collect();
            let total: f64 = on.iter().map(|&y| weights[y]).sum();
            if on.is_empty() { f64::INFINITY } else { (on.iter().map(|&y| weights[y] * (held[c][y] / best_on[y]).ln()).sum::<f64>() / total).exp() }
        })
        .collect()
}

/// The weight of each candidate's processing in the scores: one over the number of candidates
/// with its dead band. Most candidates have the rules' dead band, and with equal weights their
/// processings outvoted the others' (on the corpus: 20 of 22 within 1.25x of the best hand
/// setting with equal weights, 21 with these; NOTES.md, "The decimation filter's edge").
fn dead_band_weights(observed: &[Observed]) -> Vec<f64> {
    let band = |o: &Observed| o.ps[0].dead_band_fraction.map(f64::to_bits);
    observed.iter().map(|o| 1.0 / observed.iter().filter(|x| band(x) == band(o)).count() as f64).collect()
}

/// The scores, the choice and why; the kept candidate's observation with its settings'
/// reasons recorded.
fn finish(p: &Processing, observed: Vec<Observed>, held: &[Vec<f64>], refused: Vec<String>, folds: bool, incumbent: Incumbent) -> (Observation, Option<DelayScan>, Selection) {
    let scores = consensus(held, &dead_band_weights(&observed));
    let best = best_of(&scores);
    let candidates: Vec<Candidate> = observed
        .iter()
        .enumerate()
        .map(|(c, o)| Candidate { multiples: o.multiples, lowpass_cutoff_hz: o.ps.iter().map(|p| p.lowpass_cutoff.expect("a candidate's cut-off")).collect(), decimate: o.ps.iter().map(|p| p.decimate.expect("a candidate's decimation")).collect(), dead_band_fraction: o.ps[0].dead_band_fraction.filter(|_| p.dead_band_fraction.is_none()), held_out_pct: held[c].clone(), score: scores[c] })
        .collect();
    let (chosen, reason, warning) = choose(&candidates, best, incumbent);
    let held_out = if folds { format!("{FOLDS} contiguous spans of each estimation experiment in turn, the rows within a guard of each span not fitted on") } else { "the [[validate]] experiments".to_string() };
    let rules = observed[0].rules.clone();
    let Observed { mut obs, delay, .. } = observed.into_iter().nth(chosen).expect("the chosen candidate");
    if incumbent == Incumbent::Rules {
        for (x, rule) in obs.experiments.iter_mut().zip(&rules) {
            mark_chosen(p, &mut x.settled.choices, rule, &candidates[chosen], &reason);
        }
    }
    (obs, delay, Selection { incumbent, candidates, chosen, reason, held_out, refused, warning })
}

/// The kept candidate, why, and (an audit) the warning.
fn choose(c: &[Candidate], best: usize, incumbent: Incumbent) -> (usize, String, Option<String>) {
    let (s0, sb) = (c[0].score, c[best].score);
    match incumbent {
        Incumbent::Rules if incumbent_stands(s0, sb) => {
            let why = if c.len() == 1 { "the only candidate that could be observed".to_string() } else { format!("no candidate predicts the held-back data better by more than {:.0} % (the rules' score {s0:.4}, the best {sb:.4})", 100.0 * (KEEP - 1.0)) };
            (0, why, None)
        }
        Incumbent::Rules => (best, format!("it predicts the held-back data best: its errors are {sb:.4} x the best candidate's on each processing (geometric mean), the rules' setting's {s0:.4} x"), None),
        Incumbent::Config => {
            let warning = (s0 > WARN_ABOVE * sb).then(|| {
                format!("the config's low-pass cut-off {} Hz and decimation {} predict the held-back data {:.2} x worse than {} ({} Hz, decimation {}): its score {s0:.4} against {sb:.4} (1: the best whoever processes the data)", c[0].lowpass_cutoff_hz[0], c[0].decimate[0], s0 / sb, c[best].label(), crate::base::format_sig(c[best].lowpass_cutoff_hz[0], 5), c[best].decimate[0])
            });
            let why = format!("the config's setting, audited: its score {s0:.4}, the best candidate's {sb:.4} ({})", c[best].label());
            (0, why, warning)
        }
    }
}

/// The cut-off and decimation the config left out, as the chosen candidate has them: derived,
/// with the rules' reason and the selection's.
fn mark_chosen(p: &Processing, choices: &mut [Choice], rule: &[Choice], chosen: &Candidate, reason: &str) {
    let m = chosen.multiples.unwrap_or((1.0, 1.0));
    if chosen.dead_band_fraction.is_some() {
        if let Some(c) = choices.iter_mut().find(|c| c.key == "min_velocity") {
            c.reason = format!("{}, chosen by validation: {reason}", c.reason);
        }
    }
    let left_out = |key: &str| (key == "lowpass_cutoff" && p.lowpass_cutoff.is_none()) || (key == "decimate" && p.decimate.is_none());
    for c in choices.iter_mut().filter(|c| left_out(&c.key)) {
        let Some(r) = rule.iter().find(|r| r.key == c.key) else { continue };
        c.derived = true;
        let scaled = match c.key.as_str() {
            _ if m == (1.0, 1.0) => None,
            "lowpass_cutoff" if m.0 == 1.0 => None,
            "lowpass_cutoff" => Some(format!("{} x the rules' {}", m.0, r.value)),
            _ if m.1.is_finite() => Some(format!("its filter's cut-off at {} x the rules' (their decimation {})", m.1, r.value)),
            _ => Some(format!("a decimation that only thins the rows, its filter's cut-off at 4 x the low-pass cut-off (the rules' decimation {})", r.value)),
        };
        c.reason = match scaled {
            None => format!("{}; kept by validation", r.reason),
            Some(how) => format!("{how}, chosen by validation: {reason} (the rules' reason: {})", r.reason),
        };
    }
}
