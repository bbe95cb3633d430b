//! `idim`: a thin binary over the library's `cli` module.
use clap::Parser;

fn main() {
    // Like other Unix tools, end quietly when the reader of our output goes away
    // (`idim model show | head`) instead of panicking on a broken pipe.
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = idim::cli::Cli::parse();
    if let Err(e) = idim::cli::run(cli) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
