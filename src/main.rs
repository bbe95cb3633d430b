//! `idim`: the command line (argument parsing and one module per subcommand in `cli`) over
//! the library, which never sees a flag.
use clap::Parser;

mod cli;

fn main() {
    // Like other Unix tools, end quietly when the reader of our output goes away
    // (`idim model show | head`) instead of panicking on a broken pipe.
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = cli::Cli::parse();
    if let Err(e) = cli::run(cli) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
