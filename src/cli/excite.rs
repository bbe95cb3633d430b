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
    /// `cond` (condition number of the column-scaled base regressor) or `logdet` (D-optimality).
    #[arg(long, default_value = "cond")]
    pub criterion: String,
    /// Samples per second of the criterion and of the optimiser's constraints.
    #[arg(long, default_value_t = 10.0)]
    pub rate: f64,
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
    /// Time budget of the optimiser [s].
    #[arg(long, default_value_t = 25.0)]
    pub max_seconds: f64,
    /// Write the trajectory: TOML (a scenario's `[trajectory]`) or CSV (t, q, qd, qdd at --rate).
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
    let csv = match a.output.as_ref().map(|p| p.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase())) {
        None => false,
        Some(Some(e)) if e == "csv" => true,
        Some(Some(e)) if e == "toml" => false,
        Some(_) => return Err(Error::setting("-o", format!("{}: use a .toml (a scenario's [trajectory]) or .csv file name", a.output.as_ref().expect("given").display()))),
    };
    super::check_output(a.output.as_deref(), "-o", &[])?;
    super::check_output(a.json.as_deref(), "--json", &[])?;
    let model = super::model_arg(Some(&a.model), "tx40")?;
    if a.torque_limits && model.joints().iter().all(|j| !j.limits.tau_max.is_finite()) {
        return Err(Error::setting("--torque-limits", format!("model `{}` has no torque limit on any joint (URDF effort, or tau_max): there is nothing to keep the design within", model.name)));
    }
    let criterion = Criterion::parse(&a.criterion)
        .ok_or_else(|| Error::setting("criterion", format!("`{}`: expected `cond` or `logdet`", a.criterion)))?;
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
    let opts = ExciteOptions {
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
        max_seconds: a.max_seconds,
        ..ExciteOptions::default()
    };
    let d = design(&model, &opts)?;
    print_design(&d, &model, &a, criterion);
    if let Some(p) = &a.output {
        if csv {
            output::to_table(&d, a.rate, &p.display().to_string()).write_csv(p)?;
        } else {
            std::fs::write(p, output::to_toml(&d, &model.name)).map_err(|e| Error::io(p, e))?;
        }
        println!("trajectory written to {}", p.display());
    }
    if let Some(p) = &a.json {
        super::write_json(Some(p), &output::to_json(&d))?;
    }
    if let Some(dir) = &a.report {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let page = idim::report::html::excite_page(&d, &model)?;
        let path = dir.join("index.html");
        std::fs::write(&path, page).map_err(|e| Error::io(&path, e))?;
        println!("report written to {}", path.display());
    }
    Ok(())
}

/// The design's figures, each joint's use of its limits, and the warnings.
fn print_design(d: &idim::excite::Design, model: &idim::model::Model, a: &ExciteArgs, criterion: Criterion) {
    println!(
        "Exciting trajectory for `{}`: {} joints, {} harmonics, period {} s, criterion {}",
        model.name,
        model.dof(),
        a.harmonics,
        a.period,
        criterion.name()
    );
    println!(
        "  cond (column-scaled, sign friction, {} Hz): {:.4}   best of {} random series: {:.4} (median {:.4})",
        a.rate, d.figures.cond, d.random, d.random_best.cond, d.random_median_cond
    );
    println!("  ln det W'W: {:.4} (random best {:.4}); unscaled cond {:.4e}", d.figures.logdet, d.random_best.logdet, d.figures.cond_unscaled);
    println!(
        "  median predicted %sigma (noise {} N m): {:.4} (random best {:.4})",
        a.noise, d.figures.median_percent_sigma, d.random_best.median_percent_sigma
    );
    println!(
        "  {} criterion and {} gradient evaluations in {:.2} s; limits checked at {} Hz",
        d.evaluations, d.gradients, d.seconds, d.check_rate
    );
    for (j, u) in d.limit_use.iter().enumerate() {
        let l = model.joint(j).limits;
        let part = |what: &str, used: f64, limit: f64| if limit.is_finite() { format!("{:.1} % of {what}", 100.0 * used) } else { format!("no {what} limit") };
        println!(
            "  joint {}: uses {}, {}, {}{}",
            model.joint(j).name,
            if l.q_min.is_finite() || l.q_max.is_finite() { format!("{:.1} % of its position range", 100.0 * u[0]) } else { "no position limit".into() },
            part("velocity", u[1], l.qd_max),
            part("acceleration", u[2], l.qdd_max),
            if l.tau_max.is_finite() { format!(", {:.1} % of torque", 100.0 * u[3]) } else { String::new() }
        );
    }
    for w in &d.warnings {
        println!("warning: {w}");
    }
}
