//! `idim ilic`: IDIM-ILIC on a scenario (default: the paper's study), with a Table I-like
//! table per window, IDIM-LS on the same windows, JSON and a report folder.

use idim::error::{Error, Result};
use idim::ilic::{run_ilic, run_sweep, Formulation, IlicRun, Sweep};
use idim::report::{plot_panels, Panel};
use idim::model::ModelSource;
use idim::simulation::Scenario;
use plotters::style::{BLACK, BLUE, RED};
use serde_json::json;
use std::fmt::Write as _;
use std::path::PathBuf;

/// The paper's study (examples/emps/ilic.toml), embedded so that `idim ilic` needs no file.
const DEFAULT_SCENARIO: &str = include_str!("../../examples/emps/ilic.toml");

#[derive(clap::Args, Debug)]
pub struct IlicArgs {
    /// Scenario (TOML). Default: the paper's study (section VI-E, G).
    pub scenario: Option<PathBuf>,
    /// `paper` or `improved` (default: the scenario's, else improved).
    #[arg(long)]
    pub formulation: Option<String>,
    /// Write the windows as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Report folder (table.md, windows.json, position.png, mass.png). Default `report`.
    #[arg(long, default_value = "report")]
    pub report: PathBuf,
    /// A study instead of one run: `KEY=V1,V2,...` with KEY one of t_obs, update_rate, rate
    /// (the controller rate f_e), sigma_max, lowpass; repeatable. Both formulations unless
    /// --formulation is given. Writes sweep.md and sweep.json into the report folder.
    #[arg(long)]
    pub sweep: Vec<String>,
    /// Convergence tolerance of a sweep (relative, on every essential parameter).
    #[arg(long, default_value_t = 1e-2)]
    pub tolerance: f64,
    /// Tables as wide as they are (default: folded into blocks of windows within 100 columns).
    #[arg(long)]
    pub wide: bool,
    /// The parameters the report's small multiples show, by name, comma-separated (default: the
    /// six furthest from the truth after the last window).
    #[arg(long, value_delimiter = ',')]
    pub show: Vec<String>,
}

fn run_json(r: &IlicRun) -> serde_json::Value {
    let windows: Vec<_> = r
        .windows
        .iter()
        .map(|w| {
            let params: Vec<_> = (0..r.names.len())
                .map(|i| json!({"name": r.names[i], "value": w.chi[i], "estimate": w.estimate[i], "std_pct": w.std_pct[i], "updated": w.updated[i], "truth": w.truth[i]}))
                .collect();
            let ls: Vec<_> = w.idim_ls.as_ref().map_or(vec![], |v| {
                v.iter().enumerate().map(|(i, (x, s))| json!({"name": r.names[i], "value": x, "std_pct": s})).collect()
            });
            json!({"k": w.k, "t_end": w.t_end, "parameters": params, "tracking_error_rel": w.tracking_error_rel,
                   "torque_error_rel": w.torque_error_rel, "idim_ls": ls})
        })
        .collect();
    json!({"formulation": format!("{:?}", r.formulation).to_lowercase(), "names": r.names, "chi0": r.chi0, "windows": windows})
}

/// A parameter's value: four decimals, or four significant digits below 1e-3.
fn value(v: f64) -> String {
    if v == 0.0 || v.abs() >= 1e-3 { format!("{v:.4}") } else { format!("{v:.3e}") }
}

/// `%sigma` in three significant digits or fewer ("-" where it cannot be given).
fn pct(v: Option<f64>) -> String {
    match v {
        None => "-".into(),
        Some(v) if v >= 100.0 => format!("{v:.0}"),
        Some(v) if v >= 10.0 => format!("{v:.1}"),
        Some(v) => format!("{v:.2}"),
    }
}

/// The run as tables with the parameters as rows and the windows as columns (paper Table I
/// turned on its side), folded into blocks of windows that fit `width` characters: the
/// controller's parameters per window, then IDIM-LS on the same windows.
fn table(r: &IlicRun, width: usize) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "### IDIM-ILIC, {:?} formulation
", r.formulation);
    let _ = writeln!(s, "chi_hat after each window's update: value (%σ of its estimate), * where it updated it.
");
    let columns = |first: Option<&str>| first.into_iter().map(String::from).chain(r.windows.iter().map(|w| format!("k={} {:.1} s", w.k, w.t_end))).collect::<Vec<_>>();
    let mut t = idim::report::folded::Folded::new("parameter", columns(Some("start")));
    for (i, name) in r.names.iter().enumerate() {
        let cells = std::iter::once(value(r.chi0[i]))
            .chain(r.windows.iter().map(|w| format!("{} ({}){}", value(w.chi[i]), pct(w.std_pct[i]), if w.updated[i] { "*" } else { "" })))
            .collect();
        t.row(name.as_str(), cells);
    }
    let track = |w: &idim::ilic::WindowReport| if w.tracking_error_rel.is_finite() { format!("{:.2e}", w.tracking_error_rel) } else { "no motion".into() };
    t.row("‖e‖/‖q−q̄‖", std::iter::once(String::new()).chain(r.windows.iter().map(track)).collect());
    t.row("torque error", std::iter::once(String::new()).chain(r.windows.iter().map(|w| w.torque_error_rel.map_or("not solved".into(), |e| format!("{:.2} %", 100.0 * e)))).collect());
    s.push_str(&t.render(width));
    if r.windows.iter().any(|w| w.idim_ls.is_some()) {
        let _ = writeln!(s, "
IDIM-LS on the same windows, from the measured positions: value (%σ).
");
        let mut ls = idim::report::folded::Folded::new("parameter", columns(None));
        for (i, name) in r.names.iter().enumerate() {
            ls.row(name.as_str(), r.windows.iter().map(|w| w.idim_ls.as_ref().map_or("not solved".into(), |v| format!("{} ({})", value(v[i].0), pct(v[i].1)))).collect());
        }
        s.push_str(&ls.render(width));
    }
    if !r.refused.is_empty() {
        let _ = writeln!(s, "\nUpdates refused (parameters kept): {}", r.refused.join("; "));
    }
    if !r.failures.is_empty() {
        let _ = writeln!(s, "\nWindows not solved (parameters kept): {}", r.failures.join("; "));
    }
    s
}

pub fn run(args: IlicArgs) -> Result<()> {
    let formulation = match args.formulation.as_deref() {
        None => None,
        Some("paper") => Some(Formulation::Paper),
        Some("improved") => Some(Formulation::Improved),
        Some(o) => return Err(Error::setting("--formulation", format!("`{o}`: expected `paper` or `improved`"))),
    };
    let (scenario, default) = match &args.scenario {
        Some(p) => (Scenario::load(p)?, false),
        None => {
            // The embedded study's plant file is the built-in `emps-paper` example.
            let mut s = Scenario::from_toml_str(DEFAULT_SCENARIO)?;
            s.plant = ModelSource::Example("emps-paper".into());
            (s, true)
        }
    };
    if !args.sweep.is_empty() {
        return sweeps(&args, &scenario, formulation);
    }
    // Settings refused while building the run (`controller.initial`, `event.joint`) name the
    // scenario file.
    let named = |e: Error| match &args.scenario {
        Some(p) => e.in_config(p),
        None => e,
    };
    let main = run_ilic(&scenario, formulation).map_err(named)?;
    // The default study also shows the paper's literal formulation beside the improved one.
    let other = if default && formulation.is_none() { Some(run_ilic(&scenario, Some(Formulation::Paper))?) } else { None };
    let width = if args.wide { usize::MAX } else { 100 };
    let mut text = table(&main, width);
    if let Some(o) = &other {
        text.push('\n');
        text.push_str(&table(o, width));
    }
    println!("{text}");
    println!("({} windows, {:.2} s)", main.windows.len(), main.elapsed_s + other.as_ref().map_or(0.0, |o| o.elapsed_s));
    let mut all = vec![run_json(&main)];
    if let Some(o) = &other {
        all.push(run_json(o));
    }
    let doc = if all.len() == 1 { all.remove(0) } else { json!({"windows": all[0]["windows"], "formulation": all[0]["formulation"], "names": all[0]["names"], "paper": all[1]}) };
    let dir = &args.report;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    if let Some(p) = &args.json {
        super::write_json(Some(p), &doc)?;
    }
    std::fs::write(dir.join("table.md"), &text).map_err(|e| Error::io(dir.join("table.md"), e))?;
    super::write_json(Some(&dir.join("windows.json")), &doc)?;
    figures(dir, &scenario, &main)?;
    let runs: Vec<&IlicRun> = std::iter::once(&main).chain(other.as_ref()).collect();
    let page = idim::report::html::ilic_page(&runs, "IDIM-ILIC", &args.show)?;
    std::fs::write(dir.join("index.html"), page).map_err(|e| Error::io(dir.join("index.html"), e))?;
    println!("report written to {}", dir.display());
    Ok(())
}

/// The report's figures: `position.png` (paper Fig. 3: joint 1's reference and measured
/// position, then each joint's tracking error on its own axis) and `mass.png` (Fig. 4: the
/// parameters a payload changes, or the first one, per window against the truth, all held
/// between their updates as the controller holds them).
fn figures(dir: &std::path::Path, scenario: &Scenario, r: &IlicRun) -> Result<()> {
    let plant = scenario.plant.load()?;
    idim::report::plot_tracking(&dir.join("position.png"), &r.log, &plant, 1)?;
    let log = &r.log;
    // Held values on a grid of 2000 instants: chi_hat in force, IDIM-LS of the last window,
    // and the plant's truth (a payload is a step at its time).
    let set = scenario.ilic.clone().unwrap_or_default();
    let pm = idim::parameters::ParameterModel::new(&plant, idim::parameters::FrictionModel::Symmetric, set.offset)?;
    let t_end = log.t.last().copied().unwrap_or(0.0);
    let grid: Vec<f64> = (0..=2000).map(|k| t_end * k as f64 / 2000.0).collect();
    // The truth changes only at the payload events: one model per number of events applied.
    let mut times: Vec<f64> = scenario.events.iter().map(|e| e.t).collect();
    times.sort_by(f64::total_cmp);
    let stages: Vec<Vec<f64>> = std::iter::once(f64::NEG_INFINITY).chain(times.iter().copied()).map(|t| pm.values_of(&scenario.plant_at(&plant, t))).collect();
    let truth: Vec<&Vec<f64>> = grid.iter().map(|&t| &stages[times.iter().filter(|e| **e <= t).count()]).collect();
    let changed: Vec<usize> = (0..pm.len()).filter(|&i| truth.iter().any(|v| (v[i] - truth[0][i]).abs() > 1e-12 * (1.0 + truth[0][i].abs()))).take(4).collect();
    let shown = if changed.is_empty() { vec![0] } else { changed };
    let held = |value: &dyn Fn(&idim::ilic::WindowReport) -> f64, start: f64| -> Vec<f64> {
        grid.iter().map(|&t| r.windows.iter().take_while(|w| w.t_end <= t).last().map_or(start, value)).collect()
    };
    let series: Vec<[Vec<f64>; 3]> = shown
        .iter()
        .map(|&i| [held(&|w| w.chi[i], r.chi0[i]), held(&|w| w.idim_ls.as_ref().map_or(f64::NAN, |v| v[i].0), f64::NAN), truth.iter().map(|v| v[i]).collect()])
        .collect();
    let panels: Vec<Panel> = shown
        .iter()
        .zip(&series)
        .map(|(&i, [ilic, ls, tr])| Panel { title: format!("{}: IDIM-ILIC in force (red), IDIM-LS of the last window (blue), truth (black)", r.names[i]), y_label: r.names[i].clone(), series: vec![("IDIM-ILIC", &ilic[..], RED), ("IDIM-LS", &ls[..], BLUE), ("truth", &tr[..], BLACK)] })
        .collect();
    plot_panels(&dir.join("mass.png"), &grid, &panels, 1000)
}

/// `--sweep`: one table per swept setting.
fn sweeps(args: &IlicArgs, scenario: &Scenario, formulation: Option<Formulation>) -> Result<()> {
    if !(args.tolerance > 0.0 && args.tolerance.is_finite()) {
        return Err(Error::setting("--tolerance", format!("{}: expected a positive number", args.tolerance)));
    }
    let formulations = formulation.map_or(vec![Formulation::Improved, Formulation::Paper], |f| vec![f]);
    let requests: Vec<Sweep> = args.sweep.iter().map(|s| s.parse()).collect::<Result<_>>()?;
    let mut text = String::new();
    let mut results = Vec::new();
    for req in &requests {
        let r = run_sweep(scenario, req, &formulations, args.tolerance)?;
        let t = r.table();
        println!("{t}");
        text.push_str(&t);
        text.push('\n');
        results.push(r);
    }
    let dir = &args.report;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    std::fs::write(dir.join("sweep.md"), &text).map_err(|e| Error::io(dir.join("sweep.md"), e))?;
    let doc = json!({ "sweeps": results });
    super::write_json(Some(&dir.join("sweep.json")), &doc)?;
    if let Some(p) = &args.json {
        super::write_json(Some(p), &doc)?;
    }
    println!("sweep written to {}", dir.display());
    Ok(())
}
