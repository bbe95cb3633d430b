//! `idim study montecarlo`: BIRDy's Monte-Carlo protocol, a table per noise level.

use idim::error::Result;
use idim::study::{self, LevelSummary, Study};
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(clap::Subcommand, Debug)]
pub enum StudyCommand {
    /// BIRDy's Monte-Carlo benchmark: every method on noisy datasets of one closed loop.
    Montecarlo(MontecarloArgs),
}

#[derive(clap::Args, Debug)]
pub struct MontecarloArgs {
    /// Study file (TOML), e.g. examples/birdy/study.toml.
    pub study: PathBuf,
    /// Datasets per level (default: the file's `runs`).
    #[arg(long)]
    pub runs: Option<usize>,
    /// Only these levels (1-based, comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub levels: Vec<usize>,
    /// Write the figures as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Plot each method's e_beta across the levels (PNG or SVG).
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

pub fn run(cmd: StudyCommand) -> Result<()> {
    let StudyCommand::Montecarlo(args) = cmd;
    super::check_output(args.json.as_deref(), "--json", &["json"])?;
    super::check_output(args.plot.as_deref(), "--plot", &["png", "svg"])?;
    let s = Study::load(&args.study)?;
    let tty = std::io::stderr().is_terminal() && std::env::var_os("CI").is_none();
    let runs = args.runs.unwrap_or(s.runs);
    let clock = std::time::Instant::now();
    let levels = study::run(&s, args.runs, &args.levels, |level, done| {
        if tty {
            eprint!("\r  level {level}: {done}/{runs} datasets");
        }
    })?;
    if tty {
        eprintln!();
    }
    println!("BIRDy's Monte-Carlo protocol on `{}`: {runs} datasets per level, {} methods, {:.1} s", args.study.display(), s.methods.len(), clock.elapsed().as_secs_f64());
    for l in &levels {
        print!("{}", table(l));
    }
    if s.torque == idim::study::StudyTorque::MeanCommand {
        println!("\ntorque: the PD's mean command over each log period, rebuilt from the logged readings (the logged torque and its noise unused)");
    }
    println!("\nd_beta: (2/b) sum |b_i - b*_i| / (|b*_i| + |b_i|) (floored by the true zeros); e_beta:");
    println!("||S (b - b*)|| / ||S b*||, S the noise-free regressor's column norms, per dataset; e_b(mean):");
    println!("e_beta of the mean estimate (its bias); d_tau, d_q: the mean estimate on the noise-free loop");
    if let Some(p) = &args.plot {
        idim::report::plot_study(p, &levels)?;
        println!("plot written to {}", p.display());
    }
    if let Some(p) = &args.json {
        let v = serde_json::json!({ "runs": runs, "torque": s.torque, "levels": levels });
        std::fs::write(p, serde_json::to_string_pretty(&v).expect("figures serialise")).map_err(|e| idim::error::Error::io(p, e))?;
        println!("figures written to {}", p.display());
    }
    Ok(())
}

/// One level's Markdown table (fits 100 columns).
fn table(l: &LevelSummary) -> String {
    let mut s = format!("\nposition noise {:e} deg, torque noise {} N m\n\n", l.position_noise_deg, l.torque_noise);
    s += "| method       | conv % | d_beta % | e_beta % | e_b(mean) % | d_tau % |   d_q % | s/est | iter | sims |\n";
    s += "|--------------|-------:|---------:|---------:|------------:|--------:|--------:|------:|-----:|-----:|\n";
    for m in &l.methods {
        s += &format!(
            "| {:<12} | {:>6.1} | {:>8.3} | {:>8.4} | {:>11.4} | {:>7.4} | {:>7} | {:>5.3} | {:>4.1} | {:>4.1} |\n",
            m.method, m.converged_pct, m.d_beta_pct, m.e_beta_pct, m.e_beta_of_mean_pct, m.d_tau_pct, if m.d_q_pct.is_finite() { format!("{:.4}", m.d_q_pct) } else { "n/a".into() }, m.seconds_per_estimate, m.iterations, m.simulations
        );
        if let Some(why) = &m.d_q_unavailable {
            s += &format!("{}\n", super::wrap(&format!("  {}: d_q n/a, {why}", m.method)));
        }
        if let Some(f) = &m.first_failure {
            s += &format!("{}\n", super::wrap(&format!("  {} of {} runs failed, the first: {f}", m.failures, m.runs)));
        }
        if m.budget_stops > 0 {
            s += &format!("  {}: {} runs stopped by the iteration budget, not by the tolerance\n", m.method, m.budget_stops);
        }
    }
    s
}
