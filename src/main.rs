//! `idim`: a thin binary over the library's `cli` module.
use clap::Parser;

fn main() {
    let cli = idim::cli::Cli::parse();
    if let Err(e) = idim::cli::run(cli) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
