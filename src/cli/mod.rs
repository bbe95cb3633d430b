//! The `idim` command line: argument parsing and one module per subcommand, part of the
//! binary only (`src/main.rs` calls [`run`]).

mod bench;
mod excite;
mod identify;
mod ilic;
mod model_show;
mod predict;
mod simulate;
mod study;

use idim::error::{Error, Result};
use idim::model::{Model, ModelSource};
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};

#[derive(Parser, Debug)]
#[command(name = "idim", version, about = "Dynamic identification (IDIM-LS, IDIM-ILIC) and computed-torque control of robots")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Inspect a robot model.
    #[command(subcommand)]
    Model(ModelCommand),
    /// Predict joint torques along a trajectory (columns t, q1..qn, qd1..qdn, qdd1..qddn).
    Predict(predict::PredictArgs),
    /// IDIM-LS: identify base parameters from a log (CSV or MAT-file).
    Identify(identify::IdentifyArgs),
    /// IDIM-ILIC: iterative learning identification and CTC (default: the paper's study).
    Ilic(ilic::IlicArgs),
    /// Closed-loop simulation of a scenario (CTC, PD or cascade control, sensors, plant).
    Simulate(simulate::SimulateArgs),
    /// Design an optimal exciting trajectory (Fourier series, rest to rest, within the limits).
    Excite(excite::ExciteArgs),
    /// Benchmarks of the identification methods (BIRDy's Monte-Carlo protocol).
    #[command(subcommand)]
    Study(study::StudyCommand),
    /// Time the dynamics kernels (IDM, regressor, mass matrix, forward dynamics).
    Bench(bench::BenchArgs),
}

#[derive(Subcommand, Debug)]
pub enum ModelCommand {
    /// Joints, standard parameters, base parameters with their regrouping and the rank.
    Show(model_show::ShowArgs),
}

/// Run the command line; the binary prints an error and exits with code 1.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Model(ModelCommand::Show(a)) => model_show::run(a),
        Command::Predict(a) => predict::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Identify(a) => identify::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Ilic(a) => ilic::run(a),
        Command::Excite(a) => excite::run(a),
        Command::Study(a) => study::run(a),
    }
}

/// A model named on the command line (a file, or a built-in example: `tx40`, `planar2`,
/// `emps`), or `default_example` when none is given.
pub(crate) fn model_arg(path: Option<&Path>, default_example: &str) -> Result<Model> {
    match path {
        None => ModelSource::Example(default_example.into()).load(),
        Some(p) => ModelSource::parse(&p.display().to_string(), Path::new(".")).load(),
    }
}

/// An output file checked before the work that fills it: its extension one of `exts` (any
/// when empty) and its folder an existing directory. `-` (standard output) passes.
pub(crate) fn check_output(path: Option<&Path>, key: &str, exts: &[&str]) -> Result<()> {
    let Some(p) = path.filter(|p| p.as_os_str() != "-") else { return Ok(()) };
    let ext = p.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase());
    if !exts.is_empty() && !ext.as_deref().is_some_and(|e| exts.contains(&e)) {
        let list: Vec<String> = exts.iter().map(|e| format!(".{e}")).collect();
        return Err(Error::setting(key, format!("{}: use a {} file name", p.display(), list.join(" or "))));
    }
    let dir = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(Error::setting(key, format!("{}: the folder {} does not exist", p.display(), dir.display())));
    }
    Ok(())
}

/// The console's width: prose wraps at it, tables fold to it.
pub(crate) const WIDTH: usize = 100;

/// `line` wrapped at spaces to [`WIDTH`] characters, its continuation lines indented two
/// more than its own indentation (lines that fit, and table rows, unchanged).
pub(crate) fn wrap(line: &str) -> String {
    if line.chars().count() <= WIDTH || line.trim_start().starts_with('|') {
        return line.to_string();
    }
    let indent = line.len() - line.trim_start().len();
    let hang = " ".repeat(indent + 2);
    let (mut out, mut current) = (String::new(), line[..indent].to_string());
    let mut fresh = true;
    for word in line.split(' ').filter(|w| !w.is_empty()) {
        let extra = word.chars().count() + usize::from(!fresh);
        if !fresh && current.chars().count() + extra > WIDTH {
            out.push_str(&current);
            out.push('\n');
            current = hang.clone();
            fresh = true;
        }
        if !fresh {
            current.push(' ');
        }
        current.push_str(word);
        fresh = false;
    }
    out.push_str(&current);
    out
}

/// `println!` with each line wrapped to the console's width ([`wrap`]).
macro_rules! say {
    () => { println!() };
    ($($t:tt)*) => {{
        let text = format!($($t)*);
        for line in text.split('\n') {
            println!("{}", $crate::cli::wrap(line));
        }
    }};
}
pub(crate) use say;

pub(crate) fn write_json(path: Option<&PathBuf>, value: &serde_json::Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value).expect("JSON values serialize");
    match path {
        Some(p) => std::fs::write(p, text + "\n").map_err(|e| Error::io(p, e)),
        None => {
            println!("{text}");
            Ok(())
        }
    }
}
