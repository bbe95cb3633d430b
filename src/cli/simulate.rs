//! `idim simulate`: run a closed-loop scenario, write the log and a plot.

use idim::error::{Error, Result};
use idim::simulation::{Scenario, Simulation};
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Write the log (t, qr*, qdr*, qddr*, q*, tau*, u*) as CSV.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Plot each joint's reference and measured position, and its tracking error on its own
    /// axis (PNG or SVG).
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

pub fn run(args: SimulateArgs) -> Result<()> {
    let s = Scenario::load(&args.scenario)?;
    // The outputs are checked before the simulation, not after it.
    super::check_output(args.output.as_deref(), "-o", &["csv"])?;
    super::check_output(args.plot.as_deref(), "--plot", &["png", "svg"])?;
    // Settings the scenario's plant, controller or events refuse name the scenario file.
    let in_scenario = |e: Error| e.in_config(&args.scenario);
    let plant = s.plant.load()?;
    let controller = s.controller.build(&plant, 1.0 / s.rate).map_err(in_scenario)?;
    let mut sim = Simulation::new(&s, &plant, controller).map_err(in_scenario)?;
    let tty = std::io::stderr().is_terminal() && std::env::var_os("CI").is_none();
    let start = std::time::Instant::now();
    sim.run(|k, total| {
        if tty {
            eprint!("\r  simulating {:>5.1} %", 100.0 * k as f64 / total as f64);
        }
    })?;
    if tty {
        eprintln!("\r  simulating 100.0 %");
    }
    let elapsed = start.elapsed().as_secs_f64();
    let log = &sim.log;
    let n = log.dof();
    let sim_time = log.t.len() as f64 * sim.dt;
    println!("{} s simulated in {:.3} s ({:.0} x real time), {} samples", sim_time, elapsed, sim_time / elapsed, log.t.len());
    for j in 0..n {
        let e: Vec<f64> = log.qr[j].iter().zip(&log.q[j]).map(|(a, b)| a - b).collect();
        let mean = log.q[j].iter().sum::<f64>() / log.q[j].len() as f64;
        let spread = log.q[j].iter().map(|x| (x - mean).powi(2)).sum::<f64>();
        let emax = e.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let rel = if spread > 0.0 { format!("{:.3e}", (e.iter().map(|x| x * x).sum::<f64>() / spread).sqrt()) } else { "undefined (the joint does not move)".into() };
        println!("  joint {}: tracking error max {:.3e}, ||e|| / ||q - mean(q)|| = {rel}", j + 1, emax);
    }
    if let Some(p) = &args.output {
        log.to_table(&p.display().to_string()).write_csv(p)?;
        println!("log written to {}", p.display());
    }
    if let Some(p) = &args.plot {
        idim::report::plot_tracking(p, log, &plant, n)?;
        println!("plot written to {}", p.display());
    }
    Ok(())
}
