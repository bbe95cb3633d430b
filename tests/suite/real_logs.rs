//! Real logs: several experiments, irregular time stamps, a shifted torque channel, a logged
//! velocity, defaults derived from the data, and what they must refuse.

use crate::common::*;
use idim::identification::{run, Experiment, IdentifyConfig, IdentifyRun, TorqueDelay};
use idim::io::Table;
use idim::signal::spline_at;

/// The 6-joint arm's exact 10 s, 1 kHz log (q, qd, qdd, tau).
fn seed3() -> Table {
    Table::read_csv(data("pinocchio/seed3_dof6/trajectory.csv")).unwrap()
}

fn dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("idim-logs-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Rows `range` of `table` as a CSV, time from `t0`, the torques shifted by `shift` samples
/// (positive: the torque is logged `shift` samples late).
fn write_part(table: &Table, range: std::ops::Range<usize>, t0: f64, shift: isize, name: &str) -> std::path::PathBuf {
    let p = dir().join(name);
    let mut s = table.names.join(",") + "\n";
    for k in range.clone() {
        let row: Vec<String> = table
            .names
            .iter()
            .zip(&table.columns)
            .map(|(n, c)| {
                let v = if n == "t" {
                    t0 + (k - range.start) as f64 * 1e-3
                } else if n.starts_with("tau") {
                    c[(k as isize - shift).clamp(0, c.len() as isize - 1) as usize]
                } else {
                    c[k]
                };
                format!("{v:e}")
            })
            .collect();
        s += &(row.join(",") + "\n");
    }
    std::fs::write(&p, s).unwrap();
    p
}

fn config(extra: &str) -> IdentifyConfig {
    let text = format!(
        "model = \"{}\"\n[processing]\nlowpass_cutoff = 200.0\ndrop_start = 20\ndrop_end = 20\ndecimate = 20\n{extra}\n[estimation]\nsigma = \"unbiased\"\n",
        data("pinocchio/seed3_dof6/model.toml").display()
    );
    IdentifyConfig::parse(&text, &dir()).unwrap()
}

fn with_data(mut cfg: IdentifyConfig, files: &[&std::path::Path]) -> IdentifyRun {
    cfg.data = files.iter().map(|f| Experiment::file(*f)).collect();
    run(&cfg).unwrap()
}

#[test]
fn experiments_are_processed_on_their_own_then_stacked() {
    let t = seed3();
    let (a, b) = (write_part(&t, 0..5000, 0.0, 0, "a.csv"), write_part(&t, 5000..10001, 0.0, 0, "b.csv"));
    let stacked = with_data(config(""), &[&a, &b]);
    let fit = &stacked.identification.fit;
    assert_eq!(fit.per_experiment.len(), 2);
    assert_eq!(fit.per_experiment[0].name, "a.csv");
    // The two experiments concatenated in one file, the second restarting at its own
    // position (a jump): filtered and differentiated across the jump, the fit is worse.
    let mut jumpy = Table::new("jump");
    for (n, c) in t.names.iter().zip(&t.columns) {
        let v: Vec<f64> = if n == "t" { (0..10001).map(|k| k as f64 * 1e-3).collect() } else { c[0..5000].iter().chain(&c[0..5001]).copied().collect() };
        jumpy.push(n.clone(), v);
    }
    let j = dir().join("jump.csv");
    jumpy.write_csv(&j).unwrap();
    let concatenated = with_data(config(""), &[&j]);
    eprintln!("stacked {:.4} %, concatenated {:.4} %", fit.relative_error_pct, concatenated.identification.fit.relative_error_pct);
    assert!(fit.relative_error_pct < 1.0 && concatenated.identification.fit.relative_error_pct > 2.0 * fit.relative_error_pct);
}

#[test]
fn irregular_time_stamps_are_refused_with_the_worst_gap_or_resampled() {
    let t = seed3();
    let tt = t.column("t").unwrap();
    // Jittered stamps: every sample moved by up to +-0.3 ms, the channels interpolated from the
    // exact 1 kHz log (smooth), as a drive logging at irregular instants would record them.
    let jitter: Vec<f64> = (0..tt.len()).map(|k| if k == 0 || k + 1 == tt.len() { tt[k] } else { tt[k] + 3e-4 * (((k * 7919) % 200) as f64 / 100.0 - 1.0) }).collect();
    let mut j = Table::new("jittered");
    for (n, c) in t.names.iter().zip(&t.columns) {
        j.push(n.clone(), if n == "t" { jitter.clone() } else { spline_at(tt, c, &jitter) });
    }
    let p = dir().join("jittered.csv");
    j.write_csv(&p).unwrap();
    let mut cfg = config("");
    cfg.data = vec![Experiment::file(&p)];
    let e = run(&cfg).unwrap_err().to_string();
    assert!(e.contains("irregular time stamps") && e.contains("worst gap") && e.contains("resample"), "{e}");
    // The dead band after the decimation: the rows it drops are decided on the decimated
    // velocity, not sample by sample on the resampled one (the comparison is of the stamps).
    let after = "dead_band_stage = \"after-decimation\"";
    let regular = with_data(config(after), &[&data("pinocchio/seed3_dof6/trajectory.csv")]);
    let resampled = with_data(config(&format!("resample = 1000.0\n{after}")), &[&p]);
    let (a, b) = (regular.identification.fit.relative_error_pct, resampled.identification.fit.relative_error_pct);
    eprintln!("regular log {a:.4} %, jittered and resampled {b:.4} %");
    assert!(b < 1.5 * a + 0.05, "{b} vs {a}");
    let (rs, gs) = (&resampled.identification.solution, &regular.identification.solution);
    for i in 0..rs.values.len() {
        if gs.std_pct(i).is_some_and(|p| p < 5.0) {
            assert!((rs.values[i] - gs.values[i]).abs() <= 0.02 * gs.values[i].abs(), "{}: {} vs {}", regular.parameters.names[i], rs.values[i], gs.values[i]);
        }
    }
    // Well above the log's own (median) rate: refused, by name.
    let mut cfg = config("resample = 5000.0");
    cfg.data = vec![Experiment::file(&p)];
    let e = run(&cfg).unwrap_err().to_string();
    assert!(e.contains("well above the log's own rate") && e.contains("processing.resample") && e.contains("median step"), "{e}");
}

#[test]
fn a_shifted_torque_channel_is_found_and_aligned() {
    let t = seed3();
    let shifted = write_part(&t, 0..10001, 0.0, 3, "late.csv");
    let plain = with_data(config(""), &[&shifted]);
    let auto = with_data(config("torque_delay = \"auto\""), &[&shifted]);
    let d = auto.identification.delay.as_ref().unwrap();
    // The log's torque is a zero-order hold over each sample, which the position-derived
    // acceleration sees half a sample late: the unshifted log's own delay.
    let own = with_data(config("torque_delay = \"auto\""), &[&data("pinocchio/seed3_dof6/trajectory.csv")]).identification.delay.unwrap().delay_s;
    eprintln!("own delay {:.4} ms; torque logged 3 ms late: estimated {:.4} ms; error {:.4} % -> {:.4} %", 1e3 * own, 1e3 * d.delay_s, plain.identification.fit.relative_error_pct, auto.identification.fit.relative_error_pct);
    assert!((own - 0.5e-3).abs() < 1e-4, "half a sample: {own}");
    assert!(d.auto && (d.delay_s - own - 3e-3).abs() < 1e-4, "{}", d.delay_s);
    assert!(auto.identification.fit.relative_error_pct < 0.5 * plain.identification.fit.relative_error_pct);
    let given = with_data(config("torque_delay = 0.003"), &[&shifted]);
    assert!(given.identification.fit.relative_error_pct < 0.5 * plain.identification.fit.relative_error_pct);
    let mut cfg = config("torque_delay = 2.0");
    cfg.data = vec![Experiment::file(&shifted)];
    assert!(run(&cfg).unwrap_err().to_string().contains("tenth"));
    assert_eq!(config("torque_delay = \"auto\"").options.processing.torque_delay.map(|d| matches!(d, TorqueDelay::Auto(_))), Some(true));
}

#[test]
fn a_delay_beyond_the_bracket_is_found_by_widening_it_and_said_so() {
    // 30 ms late against the default bracket of +-20 ms: the grid's minimum sits on the edge
    // (it returned 22 ms silently, the parameters 11-48 % off); the bracket doubles until the
    // minimum is inside, and a warning says so.
    let t = seed3();
    let late = write_part(&t, 0..10001, 0.0, 30, "late30.csv");
    let own = 0.5e-3;
    let r = with_data(config("torque_delay = \"auto\""), &[&late]);
    let d = r.identification.delay.as_ref().unwrap();
    eprintln!("30 ms late: estimated {:.4} ms, bracket +-{} s", 1e3 * d.delay_s, d.bracket_s);
    assert!((d.delay_s - own - 30e-3).abs() < 1e-4 && d.bracket_s > 0.03, "{} in +-{}", d.delay_s, d.bracket_s);
    assert!(r.identification.warnings.iter().any(|w| w.contains("widened") && w.contains("torque_delay_max")), "{:?}", r.identification.warnings);
    // Given a bracket that holds it, nothing is widened nor said.
    let r = with_data(config("torque_delay = \"auto\"\ntorque_delay_max = 0.05"), &[&late]);
    let d = r.identification.delay.as_ref().unwrap();
    assert!((d.delay_s - own - 30e-3).abs() < 1e-4 && d.note.is_none() && d.bracket_s == 0.05);
}

#[test]
fn a_logged_velocity_with_a_differentiated_acceleration() {
    let run = with_data(config("derivatives = \"logged-velocity\""), &[&data("pinocchio/seed3_dof6/trajectory.csv")]);
    let truth = run.parameters.values_of(&run.model);
    let e = run.identification.fit.relative_error_pct;
    eprintln!("logged velocity: {e:.4} %");
    assert!(e < 1.0, "{e}");
    let masses: Vec<f64> = run.parameters.names.iter().zip(&run.identification.solution.values).zip(&truth).filter(|((n, _), _)| n.starts_with("Fv")).map(|((_, v), t)| (v - t) / t).collect();
    assert!(masses.iter().all(|r| r.abs() < 0.05), "{masses:?}");
}

#[test]
fn an_experiment_emptied_by_its_borders_is_named() {
    let t = seed3();
    let short = write_part(&t, 0..30, 0.0, 0, "short.csv");
    let mut cfg = config("");
    cfg.data = vec![Experiment::file(data("pinocchio/seed3_dof6/trajectory.csv")), Experiment::file(&short)];
    let e = run(&cfg).unwrap_err().to_string();
    assert!(e.contains("short.csv") && e.contains("nothing left"), "{e}");
}

#[test]
fn defaults_derived_from_the_data_are_no_worse_than_hand_tuned_settings() {
    // The EMPS benchmark's and the real TX40's configs without their [processing] tables:
    // model, data, columns (and the TX40's transmission, which describes the robot).
    let hand = IdentifyConfig::load(example("emps/identify.toml")).unwrap();
    let mut derived = hand.clone();
    derived.options.processing = Default::default();
    for (name, a, b) in [("EMPS", &hand, &derived), ("TX40", &IdentifyConfig::load(example("tx40/identify-real.toml")).unwrap(), &{
        let mut c = IdentifyConfig::load(example("tx40/identify-real.toml")).unwrap();
        c.options.processing = Default::default();
        c
    })] {
        let (ra, rb) = (run(a).unwrap(), run(b).unwrap());
        let (ea, eb) = (ra.identification.fit.relative_error_pct, rb.identification.fit.relative_error_pct);
        eprintln!("{name}: hand-tuned {ea:.3} %, derived {eb:.3} %");
        // No worse than 1.2 x the hand-tuned error (heavier parallel filtering of Y lowers it);
        // the TX40's at most 6.63 %, its defaults' before the selection by validation.
        assert!(eb <= 1.2 * ea, "{name}: {eb} against {ea}");
        assert!(name != "TX40" || eb <= 6.63, "{name}: {eb} %");
        // The best-determined parameters (%σ below 2 in both) agree within 20 %.
        let s = (&ra.identification.solution, &rb.identification.solution);
        for i in 0..ra.parameters.len() {
            if s.0.std_pct(i).is_some_and(|p| p < 2.0) && s.1.std_pct(i).is_some_and(|p| p < 2.0) {
                let (x, y) = (s.0.values[i], s.1.values[i]);
                assert!((y - x).abs() <= 0.2 * x.abs(), "{name} {}: {y} against {x}", ra.parameters.names[i]);
            }
        }
        assert!(rb.identification.observation.experiments[0].settled.choices.iter().any(|c| c.derived && c.key == "lowpass_cutoff"));
    }
}
