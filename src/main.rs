//! The `mixrank` binary: parse the command line and dispatch to the library.

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = mixrank::cli::Cli::parse();
    match mixrank::commands::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
