//! `idim excite`: design an optimal exciting trajectory for a model.

use idim::error::{Error, Result};
use idim::excite::{design, output, Cartesian, Criterion, ExciteOptions};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct ExciteArgs {
    /// Model file (TOML or URDF) or built-in example (`tx40`, `planar2`, `emps`).
    pub model: PathBuf,
    /// Period of the series [s].
    #[arg(long, default_value_t = 10.0)]
    pub period: f64,
    /// Harmonics per joint (at least 2: the series starts and ends at rest).
    #[arg(long, default_value_t = 5)]
    pub harmonics: usize,
    /// `cond` (condition number of the column-scaled base regressor), `logdet` (D-optimality)
    /// or `birdy` (BIRDy's `cond(W'W) + 100 / sigma_min(W)`, unscaled).
    #[arg(long, default_value = "cond")]
    pub criterion: String,
    /// Samples per second of the criterion (the figures). Above the coarse rate (100 samples
    /// per period) the starts run at the coarse rate and the best is
    /// refined at this one.
    #[arg(long, default_value_t = 10.0)]
    pub rate: f64,
    /// Samples per second of the CSV written with -o (evaluated from the analytic series).
    #[arg(long, default_value_t = 1000.0)]
    pub output_rate: f64,
    /// Fraction of every limit the design may use: the position range about its middle,
    /// velocity, acceleration and (with --torque-limits) torque; 0.9 leaves 5 % of the range
    /// at each end for a controller's tracking error.
    #[arg(long, default_value_t = 1.0)]
    pub range_fraction: f64,
    /// Seed of the random series (the baseline and the starts).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Rest position, comma-separated (default: the middle of each position range).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub q0: Option<Vec<f64>>,
    /// Optimiser starts, from the best random series.
    #[arg(long, default_value_t = 5)]
    pub starts: usize,
    /// Random series drawn (the baseline).
    #[arg(long, default_value_t = 20)]
    pub random: usize,
    /// Respect the model's torque limits (`tau_max`, URDF `effort`) through the IDM.
    #[arg(long)]
    pub torque_limits: bool,
    /// Keep every link origin at or above this height [m] (a table, a floor).
    #[arg(long, allow_hyphen_values = true)]
    pub floor: Option<f64>,
    /// Keep every link origin in a box: xmin,ymin,zmin,xmax,ymax,zmax [m].
    #[arg(long = "box", value_delimiter = ',', allow_hyphen_values = true)]
    pub bounds: Option<Vec<f64>>,
    /// Torque noise [N m] of the predicted %sigma.
    #[arg(long, default_value_t = 0.5)]
    pub noise: f64,
    /// Inner (L-BFGS) iterations per optimiser step: the design stops on this count, so a seed
    /// gives the same trajectory on any machine.
    #[arg(long, default_value_t = idim::excite::INNER_ITERATIONS)]
    pub iterations: usize,
    /// Criterion evaluations per optimiser start (its line searches included): what bounds
    /// the design's time.
    #[arg(long, default_value_t = idim::excite::EVALUATIONS)]
    pub evaluations: usize,
    /// Outer (multiplier) iterations per stage.
    #[arg(long, default_value_t = idim::excite::OUTER_ITERATIONS)]
    pub outer_iterations: usize,
    /// A safety time limit [s]: when it ends a start, the screen and the JSON say so, and the
    /// design then depends on the machine's speed and load. Default: none.
    #[arg(long)]
    pub max_seconds: Option<f64>,
    /// Threads the starts run on (default: one per core); the design does not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Write the trajectory: TOML (a scenario's `[trajectory]`) or CSV (t, q, qd, qdd at --output-rate).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Write the figures as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write an HTML page with the trajectory and the predicted %sigma into this directory.
    #[arg(long)]
    pub report: Option<PathBuf>,
}

pub fn run(a: ExciteArgs) -> Result<()> {
    // The outputs are checked before the design, not after it.
    let csv = output_is_csv(&a)?;
    super::check_output(a.output.as_deref(), "-o", &[])?;
    super::check_output(a.json.as_deref(), "--json", &[])?;
    let model = super::model_arg(Some(&a.model), "tx40")?;
    let opts = options(&a, &model)?;
    let d = design(&model, &opts)?;
    let output_cond = d.cond_at(&model, a.output_rate);
    print_design(&d, &model, &a, opts.criterion, output_cond);
    write_outputs(&d, &model, &a, csv, output_cond)
}

/// Whether `-o` names a CSV (else a TOML, or nothing).
fn output_is_csv(a: &ExciteArgs) -> Result<bool> {
    match a.output.as_ref().map(|p| p.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase())) {
        None => Ok(false),
        Some(Some(e)) if e == "csv" => Ok(true),
        Some(Some(e)) if e == "toml" => Ok(false),
        Some(_) => Err(Error::setting("-o", format!("{}: use a .toml (a scenario's [trajectory]) or .csv file name", a.output.as_ref().expect("given").display()))),
    }
}

/// The design's settings from the arguments, each checked against `model` where it can be.
fn options(a: &ExciteArgs, model: &idim::model::Model) -> Result<ExciteOptions> {
    if a.torque_limits && model.joints().iter().all(|j| !j.limits.tau_max.is_finite()) {
        return Err(Error::setting("--torque-limits", format!("model `{}` has no torque limit on any joint (URDF effort, or tau_max): there is nothing to keep the design within", model.name)));
    }
    let criterion = Criterion::parse(&a.criterion)
        .ok_or_else(|| Error::setting("criterion", format!("`{}`: expected `cond`, `logdet` or `birdy`", a.criterion)))?;
    let bounds = match &a.bounds {
        None => None,
        Some(v) if v.len() == 6 && v.iter().all(|x| x.is_finite()) && (0..3).all(|k| v[k] < v[k + 3]) => {
            Some(([v[0], v[1], v[2]], [v[3], v[4], v[5]]))
        }
        Some(v) => return Err(Error::setting("box", format!("{v:?}: expected xmin,ymin,zmin,xmax,ymax,zmax with min < max"))),
    };
    if a.floor.is_some_and(|f| !f.is_finite()) {
        return Err(Error::setting("floor", "must be a finite height in m"));
    }
    if !(a.output_rate > 0.0 && a.output_rate <= 100_000.0 && a.period * a.output_rate <= 10_000_000.0) {
        return Err(Error::setting("output-rate", format!("{}: expected a rate in (0, 100000] Hz and at most 1e7 samples per period", a.output_rate)));
    }
    Ok(ExciteOptions {
        period: a.period,
        harmonics: a.harmonics,
        criterion,
        rate: a.rate,
        q0: a.q0.clone(),
        seed: a.seed,
        random: a.random,
        starts: a.starts,
        torque_limits: a.torque_limits,
        cartesian: Cartesian { floor: a.floor, bounds },
        noise: a.noise,
        range_fraction: a.range_fraction,
        inner_iterations: a.iterations,
        outer_iterations: a.outer_iterations,
        evaluations: a.evaluations,
        max_seconds: a.max_seconds,
        threads: a.threads,
        ..ExciteOptions::default()
    })
}

/// The trajectory (`-o`), the figures (`--json`) and the page (`--report`) asked for.
fn write_outputs(d: &idim::excite::Design, model: &idim::model::Model, a: &ExciteArgs, csv: bool, output_cond: f64) -> Result<()> {
    if let Some(p) = &a.output {
        if csv {
            output::to_table(d, a.output_rate, &p.display().to_string()).write_csv(p)?;
        } else {
            std::fs::write(p, output::to_toml(d, &model.name)).map_err(|e| Error::io(p, e))?;
        }
        println!("trajectory written to {}", p.display());
    }
    if let Some(p) = &a.json {
        let mut v = output::to_json(d);
        v["output_rate"] = serde_json::json!(a.output_rate);
        v["cond_at_output_rate"] = serde_json::json!(output_cond);
        super::write_json(Some(p), &v)?;
    }
    if let Some(dir) = &a.report {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let page = idim::report::html::excite_page(d, model)?;
        let path = dir.join("index.html");
        std::fs::write(&path, page).map_err(|e| Error::io(&path, e))?;
        println!("report written to {}", path.display());
    }
    Ok(())
}

/// The design's figures, how its starts ended, each joint's use of its limits, and the warnings.
fn print_design(d: &idim::excite::Design, model: &idim::model::Model, a: &ExciteArgs, criterion: Criterion, output_cond: f64) {
    println!(
        "Exciting trajectory for `{}`: {} joints, {} harmonics, period {} s, criterion {}",
        model.name,
        model.dof(),
        a.harmonics,
        a.period,
        criterion.name()
    );
    println!(
        "  cond (column-scaled, sign friction, {} Hz): {:.4}, {:.3} of the best of {} random series ({:.4}; median {:.4})",
        a.rate,
        d.figures.cond,
        d.figures.cond / d.random_best.cond,
        d.random,
        d.random_best.cond,
        d.random_median_cond
    );
    println!("  cond at the output rate {} Hz: {:.4}", a.output_rate, output_cond);
    println!("  ln det W'W: {:.4} (random best {:.4}); unscaled cond {:.4e}", d.figures.logdet, d.random_best.logdet, d.figures.cond_unscaled);
    if criterion == Criterion::Birdy {
        println!("  BIRDy's cond(W'W) + 100 / sigma_min(W): {:.6e} (random best {:.6e})", d.figures.birdy, d.random_best.birdy);
    }
    println!(
        "  median predicted %sigma (noise {} N m): {:.4} (random best {:.4})",
        a.noise, d.figures.median_percent_sigma, d.random_best.median_percent_sigma
    );
    println!("  {} criterion and {} gradient evaluations in {:.2} s; limits checked at {} Hz", d.evaluations, d.gradients, d.seconds, d.check_rate);
    let ended: Vec<String> = d.starts.iter().map(|s| format!("{} ({:.4})", s.stopped_by, s.cond)).collect();
    println!("  starts at {} Hz: {}", d.starts.first().map_or(a.rate, |s| s.rate), ended.join(", "));
    if let Some(r) = &d.refine {
        println!("  best refined at {} Hz: {} ({:.4} from {:.4})", r.rate, r.stopped_by, r.cond, r.start_cond);
    }
    if d.range_fraction < 1.0 {
        println!("  limits used as a fraction of the model's; the design was allowed {} of each", d.range_fraction);
    }
    for (j, u) in d.limit_use.iter().enumerate() {
        let part = |what: &str, used: Option<f64>| used.map_or(format!("no {what} limit"), |v| format!("{:.1} % of {what}", 100.0 * v));
        println!(
            "  joint {}: uses {}, {}, {}, {}",
            model.joint(j).name,
            part("position range", u[0]),
            part("velocity", u[1]),
            part("acceleration", u[2]),
            part("torque", u[3])
        );
    }
    for w in &d.warnings {
        println!("warning: {w}");
    }
}
