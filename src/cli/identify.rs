//! `idim identify`: IDIM-LS on a log, with a parameter table, cross-validation, JSON, a
//! plot and the identified model.

use super::say;
use idim::base::format_sig;
use idim::error::Result;
use idim::identification::model_out::{check_target, identified_model, write_model};
use idim::identification::{Experiment, IdentifyConfig};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct IdentifyArgs {
    /// Identification config (TOML).
    pub config: PathBuf,
    /// Estimation data (CSV or MAT), overriding the config's `data`.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Cross-validation data, overriding the config's `validate`.
    #[arg(long)]
    pub validate: Option<PathBuf>,
    /// Write the results as JSON to this file (`-` for standard output).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Plot measured and estimated torque and the error (PNG or SVG by extension).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write a self-contained HTML report, DIR/index.html.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Write the identified model (TOML, or URDF for a model read from one), by extension.
    #[arg(long)]
    pub write_model: Option<PathBuf>,
}

/// A percentage, or why there is none (a zero torque on those rows).
fn pct(x: f64) -> String {
    if x.is_finite() { format!("{x:.4} %") } else { "undefined (the torque is zero on these rows)".into() }
}

/// "M1R is confounded on this log: its column is 0.5 x Fv1's, so Fv1 estimates Fv1 + 0.5 M1R".
fn confounded_lines(names: &[String], s: &idim::identification::LsSolution) -> Vec<String> {
    s.confounded
        .iter()
        .map(|(d, with)| {
            let combo: Vec<String> = with.iter().map(|(k, c)| format!("{} x {}", format_sig(*c, 4), names[*k])).collect();
            let est: Vec<String> = with.iter().map(|(k, c)| format!("{} estimates {} + {} {}", names[*k], names[*k], format_sig(*c, 4), names[*d])).collect();
            format!("{} is confounded with other parameters on this log: its column is {} (so {})", names[*d], combo.join(" + "), est.join("; "))
        })
        .collect()
}

pub fn run(args: IdentifyArgs) -> Result<()> {
    let mut cfg = IdentifyConfig::load(&args.config)?;
    if let Some(d) = &args.data {
        cfg.data = vec![Experiment::file(d)];
    }
    if let Some(v) = &args.validate {
        cfg.validate = vec![Experiment::file(v)];
    }
    // The outputs are checked before the identification, not after it.
    super::check_output(args.json.as_deref(), "--json", &[])?;
    super::check_output(args.plot.as_deref(), "--plot", &["png", "svg"])?;
    super::check_output(args.write_model.as_deref(), "--write-model", &[])?;
    if let Some(p) = &args.write_model {
        check_target(p, &cfg)?;
    }
    // Settings refused once the data are read (`columns.q`, `known.M9`) name the config file.
    let run = idim::identification::run(&cfg).map_err(|e| e.in_config(&args.config))?;
    let report = idim::identification::run_json(&run);
    if let Some(p) = &args.json {
        if p.as_os_str() == "-" {
            return super::write_json(None, &report);
        }
        super::write_json(Some(p), &report)?;
    }
    let data = run.experiments.iter().map(|e| e.display()).collect::<Vec<_>>().join(", ");
    let id = &run.identification;
    let method = id.method_name();
    say!("{method} on {data} ({} rows after decimation, {} parameters, rank {})", id.fit.rows, run.parameters.len(), id.solution.rank);
    if let Some(r) = &id.refined {
        let last = r.steps.last().map_or(f64::NAN, |s| s.parameter_change);
        let how = if r.converged { "the parameters stopped moving" } else { "stopped by the iteration budget, not converged" };
        say!(
            "{method}: {} iterations ({} closed-loop simulations{}, {:.3} s), last relative parameter change {last:.3e}: {how}",
            r.steps.len(),
            r.simulations,
            if r.projected > 0 { format!(", {} with the estimate's consistent neighbour or a damped step", r.projected) } else { String::new() },
            r.seconds
        );
    }
    print_processing(id);
    print_parameters(id);
    print_fit(&run, &cfg);
    write_outputs(&args, &run)
}

/// How each log was processed: resampling, the derived settings and their spectra, the
/// selection, the torque delay, the warnings.
fn print_processing(id: &idim::identification::Identification) {
    for x in &id.observation.experiments {
        if let Some(j) = &x.jitter {
            say!("{} resampled: its time stamps had a median step of {:.6e} s (mean {:.6e} s, std {:.3e} s, smallest {:.6e} s, worst gap {:.6e} s at row {})", x.name, j.median_step, j.mean_step, j.std_step, j.min_step, j.max_step, j.max_row);
            if j.gaps > 0 {
                say!("  {} gaps longer than 1.5 median steps ({} samples missing) bridged: positions by the natural cubic spline, torques linearly", j.gaps, j.missing_samples);
            }
        }
        let derived: Vec<String> = x.settled.choices.iter().filter(|c| c.derived).map(|c| format!("{} = {} ({})", c.key, c.value, c.reason)).collect();
        if !derived.is_empty() {
            say!("settings derived from {}:", x.name);
            print_spectra(&x.settled);
            for d in derived {
                say!("  {d}");
            }
        }
    }
    if let Some(sel) = &id.selection {
        print_selection(sel);
    }
    if let Some(d) = &id.delay {
        say!("torque delay {:.6} s ({})", d.delay_s, if d.auto { format!("estimated: the least residual over {} delays", d.scan.len()) } else { "set in the config".into() });
    }
    for w in &id.warnings {
        say!("warning: {w}");
    }
}

/// The IDIM-LS estimate with sigma, the parameters not excited or confounded, the consistent set.
fn print_parameters(id: &idim::identification::Identification) {
    let s = &id.solution;
    let w = id.names.iter().map(|n| n.len()).max().unwrap_or(4).max(9);
    say!("  {:<w$} {:>14} {:>12} {:>9}", "parameter", "value", "σ", "%σ");
    for i in 0..id.names.len() {
        if s.excited[i] {
            let pct = s.std_pct(i).map_or("-".to_string(), |v| format!("{v:.4}"));
            say!("  {:<w$} {:>14} {:>12} {:>9}", id.names[i], format_sig(s.values[i], 8), format_sig(s.std[i], 4), pct);
        } else {
            say!("  {:<w$} {:>14} {:>12} {:>9}", id.names[i], "not excited", "-", "-");
        }
    }
    let not_excited: Vec<&str> = (0..id.names.len()).filter(|&i| !s.excited[i]).map(|i| id.names[i].as_str()).collect();
    if !not_excited.is_empty() {
        say!("  not excited by this trajectory (not estimated): {}", not_excited.join(", "));
    }
    for line in confounded_lines(&id.names, s) {
        say!("  {line}");
    }
    say!("condition number {:.4}", s.condition_number);
    if let Some(c) = &id.consistent {
        print_consistent(&id.names, c, &id.std());
    }
}

/// The torque fit, per joint and experiment, and the cross-validation.
fn print_fit(run: &idim::identification::IdentifyRun, cfg: &IdentifyConfig) {
    let fit = &run.identification.fit;
    say!("relative error {:.4} %  (error norm {:.4}, residual std {:.4})", fit.relative_error_pct, fit.error_norm, fit.residual_std);
    if run.model.dof() > 1 {
        for j in &fit.per_joint {
            say!("  joint {}: relative error {}, rms {:.4}", j.joint, pct(j.relative_error_pct), j.rms);
        }
    }
    if fit.per_experiment.len() > 1 {
        for e in &fit.per_experiment {
            say!("  experiment {}: relative error {} ({} rows)", e.name, pct(e.relative_error_pct), e.rows);
        }
    }
    if let Some(f) = &run.validation {
        let v = cfg.validate.iter().map(|e| e.display()).collect::<Vec<_>>().join(", ");
        say!("cross-validation on {v}: relative error {:.4} %, condition number {:.4}, error norm {:.4}", f.relative_error_pct, f.condition_number, f.error_norm);
        if f.per_experiment.len() > 1 {
            for e in &f.per_experiment {
                say!("  experiment {}: relative error {}", e.name, pct(e.relative_error_pct));
            }
        }
    }
}

/// `--write-model`, `--report`, `--plot`.
fn write_outputs(args: &IdentifyArgs, run: &idim::identification::IdentifyRun) -> Result<()> {
    if let Some(p) = &args.write_model {
        let m = identified_model(run)?;
        write_model(p, &m)?;
        say!("identified model written to {}", p.display());
        for note in m.notes.iter().filter(|n| n.starts_with("NOT PHYSICALLY")) {
            say!("  {note}");
        }
    }
    if let Some(dir) = &args.report {
        std::fs::create_dir_all(dir).map_err(|e| idim::Error::io(dir, e))?;
        let page = idim::report::html::identification_page(run, &format!("IDIM-LS: {}", args.config.display()))?;
        let path = dir.join("index.html");
        std::fs::write(&path, page).map_err(|e| idim::Error::io(&path, e))?;
        say!("report written to {}", path.display());
    }
    if let Some(p) = &args.plot {
        idim::report::plot_identification(p, &run.identification, &run.model)?;
        say!("plot written to {}", p.display());
    }
    Ok(())
}

/// Each joint's noise floor and bands, as the derived settings read them.
fn print_spectra(st: &idim::identification::settle::Settled) {
    let noise: Vec<String> = st.spectra.iter().map(|s| format_sig(s.noise_rms, 3)).collect();
    let bands: Vec<String> = st.spectra.iter().map(|s| format_sig(s.band_hz, 4)).collect();
    let limited: Vec<String> = st.spectra.iter().map(|s| if s.noise_limited_hz.is_finite() { format_sig(s.noise_limited_hz, 4) } else { "inf".into() }).collect();
    say!("  per joint: noise floor (white-equivalent rms) {}; motion band [Hz] {}; noise-limited band [Hz] {}", noise.join(", "), bands.join(", "), limited.join(", "));
    say!("  motion band {} Hz (the widest joint), noise-limited band {} Hz (the most limited)", format_sig(st.excitation_hz, 4), format_sig(st.noise_limited_hz, 4));
}

/// The candidates the selection scored, and which it kept.
fn print_selection(sel: &idim::identification::select::Selection) {
    say!("settings chosen by validation ({}):", sel.held_out);
    say!("    {:<28} {:>14} {:>9} {:>9} {:>13}", "candidate", "cut-off [Hz]", "decimate", "score", "own error %");
    for (i, c) in sel.candidates.iter().enumerate() {
        let mark = if i == sel.chosen { "*" } else { " " };
        let label = c.label();
        let own = c.held_out_pct.get(i).map_or("-".into(), |v| format!("{v:.4}"));
        say!("  {mark} {label:<28} {:>14} {:>9} {:>9.4} {:>13}", format_sig(c.lowpass_cutoff_hz[0], 5), c.decimate[0], c.score, own);
    }
    say!("  kept: {}", sel.reason);
    for r in &sel.refused {
        say!("  not observed: {r}");
    }
}

/// The consistent estimate: values beside the LS ones, bodies, what the prior decided.
fn print_consistent(names: &[String], c: &idim::consistency::ConsistentSolution, std: &[f64]) {
    say!("physically consistent estimate (every body's pseudo-inertia positive definite, rotor inertias and friction positive):");
    say!("  relative error {:.4} % (least squares {:.4} %, best consistent fit {:.4} %)", c.relative_error_pct, c.unconstrained_error_pct, c.best_consistent_error_pct);
    say!("  prior weight {:.3e}: {}", c.prior_weight, c.weight_reason);
    let w = names.iter().map(|n| n.len()).max().unwrap_or(4).max(9);
    say!("  (sigma: the local covariance of the consistent problem)");
    say!("  {:<w$} {:>14} {:>12} {:>9}", "parameter", "value", "sigma", "%sigma");
    for ((n, v), sd) in names.iter().zip(&c.values).zip(std) {
        let pct = if *v != 0.0 { format!("{:.4}", 100.0 * sd / v.abs()) } else { "-".into() };
        say!("  {n:<w$} {:>14} {:>12} {:>9}", format_sig(*v, 8), format_sig(*sd, 4), pct);
    }
    say!("  {:<8} {:<16} {:>10} {:>30} {:>11} {:>10}", "body", "link", "mass [kg]", "centre of mass [m]", "margin", "divergence");
    for b in &c.bodies {
        let com = format!("({:.4}, {:.4}, {:.4})", b.com[0], b.com[1], b.com[2]);
        say!("  {:<8} {:<16} {:>10.4} {:>30} {:>11.3e} {:>10.4}", b.joint, idim::io::printable(&b.name), b.mass, com, b.margin, b.divergence);
    }
    if !c.undetermined.is_empty() {
        say!("  set by the prior, not the data ({}): {}", c.undetermined.len(), c.undetermined.join(", "));
    }
    for b in &c.active_bounds {
        say!("  bound reached: {b}");
    }
    for n in &c.notes {
        say!("  note: {n}");
    }
}
