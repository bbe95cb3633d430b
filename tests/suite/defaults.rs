//! Defaults on logs nobody tuned for: closed-loop simulations from the defaults corpus
//! (examples/corpus) with encoder noise, a real arm's jittered log with dropped packets, and
//! the settings the config gives audited by the same scores as the derived ones.

#[path = "../../examples/corpus/cases.rs"]
#[allow(dead_code)]
mod cases;
#[path = "../../examples/corpus/score.rs"]
#[allow(dead_code)]
mod score;

use cases::{config_text, simulate, write_log, Case, Irregular};
use idim::identification::{run, IdentifyConfig, IdentifyRun};
use std::path::PathBuf;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("idim-defaults-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A corpus case simulated and written; its config with `processing` (hold midpoint given: the
/// logs hold the controller's command).
struct Written {
    case: Case,
    val: idim::simulation::SimLog,
    est_path: PathBuf,
    val_path: PathBuf,
}

fn written(case: Case) -> Written {
    let (est, val) = (simulate(&case, false), simulate(&case, true));
    let (est_path, val_path) = (dir().join(format!("{}-est.csv", case.name)), dir().join(format!("{}-val.csv", case.name)));
    write_log(&case, &est, &est_path);
    write_log(&case, &val, &val_path);
    Written { case, val, est_path, val_path }
}

impl Written {
    fn run(&self, processing: &str) -> IdentifyRun {
        run(&self.config(processing)).unwrap()
    }
    fn config(&self, processing: &str) -> IdentifyConfig {
        IdentifyConfig::parse(&config_text(&self.case, &self.est_path, &self.val_path, processing), &cases::repo()).unwrap()
    }
    /// The torque error [%] of a run's parameters on the held-out trajectory's noise-free
    /// reference, against the true robot's.
    fn model_error(&self, r: &IdentifyRun) -> f64 {
        score::Truth::new(&self.case.model(), &r.parameters, &self.val).error_pct(r.identification.values())
    }
}

/// The 2-joint arm under CTC at 1 kHz with 1e-4 rad of white encoder noise (`tag`: the test's
/// own files; the tests run side by side).
fn planar2_noisy(tag: &str) -> Written {
    let mut c = Case::base(&format!("planar2-1e-4-{tag}"), "planar2");
    c.duration = 30.0;
    written(c)
}

#[test]
fn white_encoder_noise_no_longer_passes_for_motion() {
    let w = planar2_noisy("band");
    let r = w.run("");
    let st = &r.identification.observation.experiments[0].settled;
    // The motion is below 0.5 Hz (5 harmonics of 0.1 Hz); the raw periodogram put the band at
    // 477 Hz, its noise holding more than 1 % of the velocity energy.
    assert!(st.excitation_hz > 0.4 && st.excitation_hz < 0.8, "band {} Hz", st.excitation_hz);
    for s in &st.spectra {
        assert!((s.noise_rms / 1e-4 - 1.0).abs() < 0.1, "noise floor {} against 1e-4", s.noise_rms);
    }
    assert!(st.noise_limited_hz > 3.0 && st.noise_limited_hz < 20.0, "noise-limited band {}", st.noise_limited_hz);
    // The held-out trajectory's torque from the identified parameters: within a few 1e-4 of
    // the true robot's (the old defaults were 12 %, hand settings 0.02-0.04 %).
    let e = w.model_error(&r);
    eprintln!("planar2 1e-4: model error {e:.4} % with {} Hz / {}", st.lowpass_cutoff, st.decimate);
    assert!(e < 0.1, "{e}");
    let sel = r.identification.selection.as_ref().expect("a selection: every setting derived");
    assert!(sel.candidates.len() >= 3 && sel.chosen < sel.candidates.len(), "{sel:?}");
    assert!(sel.candidates.iter().all(|c| c.score >= 1.0 - 1e-12 && c.held_out_pct.iter().all(|v| v.is_finite())), "{sel:?}");
    assert!(sel.held_out.contains("[[validate]]"), "the validation experiments are scored on: {}", sel.held_out);
}

#[test]
fn settings_the_config_gives_are_warned_about_only_when_the_scores_find_them_worse() {
    let w = planar2_noisy("audit");
    let settings = |r: &IdentifyRun| r.identification.warnings.iter().filter(|x| x.contains("cut-off") || x.contains("decimation")).cloned().collect::<Vec<_>>();
    // Good hand settings (20 Hz, /50): no warning, though the old rules flagged both.
    let good = w.run("lowpass_cutoff = 20.0\ndecimate = 50");
    assert!(settings(&good).is_empty(), "{:?}", settings(&good));
    // What the old defaults chose on this log (400 Hz, no decimation): audited, warned about
    // with the better candidate named and by how much.
    let bad = w.run("lowpass_cutoff = 400.0\ndecimate = 1");
    let warned = settings(&bad);
    assert!(warned.iter().any(|x| x.contains("predict the held-back data") && x.contains("worse than") && x.contains("noise-limited band")), "{warned:?}");
    let sel = bad.identification.selection.as_ref().expect("an audit");
    assert_eq!(sel.chosen, 0, "the config's setting is kept");
    assert!(sel.candidates[0].score > 1.25 * sel.candidates.iter().map(|c| c.score).fold(f64::INFINITY, f64::min));
    assert!(w.model_error(&bad) > 5.0 * w.model_error(&good), "the audit is right: {} against {}", w.model_error(&bad), w.model_error(&good));
}

#[test]
fn held_back_spans_choose_without_a_validation_log() {
    let w = planar2_noisy("spans");
    let mut cfg = w.config("");
    cfg.validate.clear();
    let r = run(&cfg).unwrap();
    let sel = r.identification.selection.as_ref().unwrap();
    assert!(sel.held_out.contains("contiguous spans"), "{}", sel.held_out);
    let e = w.model_error(&r);
    assert!(e < 0.1, "{e}");
    // The choice is recorded with the settings: derived, with the rules' reason and the selection's.
    let st = &r.identification.observation.experiments[0].settled;
    let cut = st.choices.iter().find(|c| c.key == "lowpass_cutoff").unwrap();
    assert!(cut.derived && cut.reason.contains("validation"), "{cut:?}");
}

#[test]
fn the_decimation_filters_transient_is_left_out_after_the_filter_not_before_it() {
    // The 2-joint arm logged at 10 kHz with 1e-4 rad of encoder noise (the corpus's draw 5).
    // The decimation filter starts on the first kept sample, whose acceleration noise (in W,
    // not in Y) its response carries over a second of rows: dropping that second as input
    // samples before the filter only moved the edge (9 % model error at this setting, against
    // 0.04-0.4 % for its neighbours).
    let mut c = Case::base("planar2-10kHz-edge", "planar2");
    (c.rate, c.duration, c.noise_seed) = (10_000.0, 20.0, 5);
    let w = written(c);
    let setting = "lowpass_cutoff = 107.02341137123746\ndecimate = 299";
    let r = w.run(setting);
    let st = &r.identification.observation.experiments[0].settled;
    assert!(st.edge_start > 20 && st.edge_start == st.edge_end, "{} and {} rows", st.edge_start, st.edge_end);
    assert!(st.choices.iter().any(|c| c.key == "edge_rows" && c.derived && c.reason.contains("decimation filter's transient")), "{:?}", st.choices);
    let nout = r.identification.observation.experiments[0].t.len();
    let used = &r.identification.observation.used;
    assert!(used.iter().enumerate().all(|(k, u)| !(*u && st.is_edge_row(k % nout, nout))) && used.iter().filter(|u| **u).count() > nout, "the edge rows are left out, the others kept");
    let e = w.model_error(&r);
    assert!(e < 0.2, "model error {e} %");
    // The same data dropped before the filter instead (borders given: nothing left out after).
    let before = st.drop_start + st.edge_start * 299;
    let old = w.run(&format!("{setting}\ndrop_start = {before}\ndrop_end = {before}"));
    let ost = &old.identification.observation.experiments[0].settled;
    assert_eq!((ost.edge_start, ost.edge_end), (0, 0));
    let e_old = w.model_error(&old);
    eprintln!("10 kHz: model error {e:.4} % with the edge rows left out after the filter, {e_old:.4} % with the samples dropped before it");
    assert!(e_old > 5.0 * e, "model error {e_old} % with the transient dropped before the filter, {e} % after");
}

#[test]
fn a_robot_log_with_jittered_stamps_and_dropped_packets_resamples_at_its_nominal_rate() {
    // A 2 % chance of dropping a burst of up to 8 packets: a mean step near 1.04 ms while the
    // controller ran at 1 kHz; the median step is the controller's period.
    let mut c = Case::base("planar2-jitter", "planar2");
    c.duration = 20.0;
    c.irregular = Some(Irregular { jitter: 1e-4, drop: 0.02, burst: 8 });
    let w = written(c);
    let r = w.run("resample = 1000.0");
    let j = r.identification.observation.experiments[0].jitter.expect("resampled");
    assert!(j.mean_step > 1.02e-3 && (j.median_step - 1e-3).abs() < 2e-5, "{j:?}");
    assert!(j.gaps > 50 && j.missing_samples > j.gaps, "{j:?}");
    assert!(w.model_error(&r) < 1.0, "{}", w.model_error(&r));
    // Well above the median rate: refused by name.
    let e = run(&w.config("resample = 2000.0")).unwrap_err().to_string();
    assert!(e.contains("processing.resample") && e.contains("median step"), "{e}");
}

#[test]
fn a_sticking_joint_is_identified_better_with_the_dead_band_before_the_decimation() {
    // The EMPS drive under CTC with its sticking friction: the rests' static force, smeared by
    // the parallel filter into the moving rows, biased the estimate.
    let mut c = Case::base("emps-stick", "emps");
    c.encoder_noise = 1e-6;
    c.duration = 30.0;
    let w = written(c);
    let settings = "lowpass_cutoff = 33.0\ndecimate = 24\nmin_velocity = 0.003";
    let before = w.run(settings);
    let after = w.run(&format!("{settings}\ndead_band_stage = \"after-decimation\""));
    let (b, a) = (w.model_error(&before), w.model_error(&after));
    eprintln!("EMPS: model error {b:.4} % before the decimation, {a:.4} % after");
    assert!(b < 0.5 * a, "{b} against {a}");
    // A torque delay shifts Y against W: the masking before the filter is refused with one.
    let text = config_text(&w.case, &w.est_path, &w.val_path, &format!("{settings}\ndead_band_stage = \"before-decimation\"\ntorque_delay = 0.001"));
    let e = IdentifyConfig::parse(&text, &cases::repo()).unwrap_err().to_string();
    assert!(e.contains("processing.dead_band_stage") && e.contains("torque_delay"), "{e}");
}

#[test]
fn fast_motion_raises_the_dead_band_to_what_the_low_pass_smears_into_the_rests() {
    // The corpus's 2-joint arm at 5 Hz (10 harmonics of 0.5 Hz, 1e-4 rad): each joint sticks
    // at its reversals, and the rules' low-pass (about 60 Hz, at 8 x the band) spreads the
    // velocity of a joint leaving a rest back into it, 2.7 and 4.0 % of the peak speeds: at the
    // rules' 2 % the stuck samples with their static friction stay in the fit.
    let mut errors = (Vec::new(), Vec::new());
    for seed in 0..4 {
        let mut c = Case::base(&format!("planar2-5Hz-smear-{seed}"), "planar2");
        (c.period, c.harmonics, c.duration, c.noise_seed) = (2.0, 10, 20.0, seed);
        let peaks = score::peak_speeds(&simulate(&c, false));
        let w = written(c);
        let derived = w.run("select = false");
        let st = &derived.identification.observation.experiments[0].settled;
        let band = st.choices.iter().find(|c| c.key == "min_velocity").unwrap();
        assert!(band.derived && band.reason.contains("smears"), "{band:?}");
        assert!(st.min_velocity[0] > 0.025 * peaks[0], "joint 1's dead band {} against its peak speed {}", st.min_velocity[0], peaks[0]);
        let two = w.run(&format!("select = false\nlowpass_cutoff = {}\ndecimate = {}\nmin_velocity = [{}, {}]", st.lowpass_cutoff, st.decimate, 0.02 * peaks[0], 0.02 * peaks[1]));
        errors.0.push(w.model_error(&derived));
        errors.1.push(w.model_error(&two));
        if seed == 0 {
            // With the selection: a dead band candidate whose share the smear overrides on
            // every joint is the same processing as another, and is not scored twice.
            let r = w.run("");
            let sel = r.identification.selection.as_ref().unwrap();
            assert!(sel.refused.iter().any(|x| x.contains("the same processing as")), "{:?}", sel.refused);
            for (i, a) in sel.candidates.iter().enumerate() {
                assert!(sel.candidates[..i].iter().all(|b| b.held_out_pct != a.held_out_pct), "{} scored twice: {sel:?}", a.label());
            }
        }
    }
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let (d, two) = (rms(&errors.0), rms(&errors.1));
    eprintln!("planar2 at 5 Hz: model error {d:.4} % with the smear's dead band, {two:.4} % with 2 %: {errors:?}");
    assert!(d < 0.9 * two, "{d} against {two}");
}

#[test]
fn the_score_within_the_motion_band_ranks_the_quantised_emps_candidates_as_their_true_errors_do() {
    // The EMPS drive with its position quantised to 20 µm: the rules' 40 Hz cut-off against
    // half of it at the same decimation. Their held-back residuals share the torque noise,
    // which made their plain mean squares differ by 0.3 % the wrong way (NOTES.md, "Near-ties").
    let mut c = Case::base("emps-quant-score", "emps");
    (c.encoder_noise, c.counts) = (0.0, 50.0);
    let w = written(c);
    let r = w.run("");
    let sel = r.identification.selection.as_ref().expect("a selection: every setting derived");
    let score = |m: (f64, f64)| sel.candidates.iter().find(|c| c.multiples == Some(m)).unwrap_or_else(|| panic!("no candidate {m:?}: {sel:?}"));
    let (rules, half) = (score((1.0, 1.0)), score((0.5, 1.0)));
    assert!(half.score < rules.score - 0.01, "half the cut-off scores {} against the rules' {}", half.score, rules.score);
    // And the truth agrees: half the cut-off predicts the true robot's torque better.
    let explicit = |c: &idim::identification::select::Candidate| w.run(&format!("lowpass_cutoff = {}\ndecimate = {}", c.lowpass_cutoff_hz[0], c.decimate[0]));
    let (e_rules, e_half) = (w.model_error(&explicit(rules)), w.model_error(&explicit(half)));
    assert!(e_half < 0.7 * e_rules, "model error {e_half} % at half the cut-off against {e_rules} %");
}

#[test]
fn the_selection_scores_a_wider_dead_band_and_keeps_it_where_it_predicts_better() {
    // The quantised EMPS again: its stops are long, and at 2 % of the peak speed the dead band
    // leaves in rows whose sign(qd) follows the quantisation steps. The first round keeps half
    // the rules' cut-off (the test above); the second scores the 1 % and 5 % dead bands at the
    // rules' setting and at that one, and keeps a 5 % one.
    let mut c = Case::base("emps-quant-dead-band", "emps");
    (c.encoder_noise, c.counts) = (0.0, 50.0);
    let w = written(c);
    let r = w.run("");
    let sel = r.identification.selection.as_ref().expect("a selection: every setting derived");
    let wide: Vec<_> = sel.candidates.iter().filter(|c| c.dead_band_fraction == Some(0.05)).map(|c| c.multiples).collect();
    assert!(wide.contains(&Some((1.0, 1.0))) && wide.contains(&Some((0.5, 1.0))), "{sel:?}");
    let chosen = &sel.candidates[sel.chosen];
    assert_eq!(chosen.dead_band_fraction, Some(0.05), "{sel:?}");
    let narrow = sel.candidates.iter().find(|c| c.dead_band_fraction.is_none() && c.multiples == chosen.multiples).expect("the same setting at 2 %");
    assert_eq!((&chosen.lowpass_cutoff_hz, &chosen.decimate), (&narrow.lowpass_cutoff_hz, &narrow.decimate));
    let choice = r.identification.observation.experiments[0].settled.choices.iter().find(|c| c.key == "min_velocity").expect("a derived dead band");
    assert!(choice.reason.starts_with("5 % of each joint's peak speed") && choice.reason.contains("chosen by validation"), "{}", choice.reason);
    // The truth agrees: the same cut-off and decimation with the default 2 % predicts the
    // true robot's torque worse.
    let two = w.run(&format!("lowpass_cutoff = {}\ndecimate = {}", narrow.lowpass_cutoff_hz[0], narrow.decimate[0]));
    let (e_wide, e_narrow) = (w.model_error(&r), w.model_error(&two));
    assert!(e_wide < 0.7 * e_narrow, "model error {e_wide} % with the 5 % dead band against {e_narrow} % with 2 %");
    // A share outside (0, 1) is refused by name.
    for bad in ["nan", "-0.1", "0", "1e300"] {
        let text = config_text(&w.case, &w.est_path, &w.val_path, &format!("dead_band_fraction = {bad}"));
        let e = IdentifyConfig::parse(&text, &cases::repo()).unwrap_err().to_string();
        assert!(e.contains("processing.dead_band_fraction") && e.len() < 300, "{bad}: {e}");
    }
    // A share given in the config is used as given, and no other is scored.
    let given = w.run("dead_band_fraction = 0.03");
    let sel = given.identification.selection.as_ref().expect("a selection");
    assert!(sel.candidates.iter().all(|c| c.dead_band_fraction.is_none()), "{sel:?}");
}
