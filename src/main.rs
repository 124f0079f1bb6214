//! The `mixrank` binary: parse the command line and dispatch to the library. The command line
//! ([`cli`]) and what each subcommand does ([`commands`]) live here, behind the binary; all the
//! work is in the `mixrank` library.

mod cli;
mod commands;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = cli::Cli::parse();
    match commands::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        // The reader of our output went away (`| head`): stop quietly, with the status a
        // tool killed by SIGPIPE has.
        Err(err)
            if err.chain().any(|e| {
                e.downcast_ref::<std::io::Error>()
                    .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
            }) =>
        {
            std::process::ExitCode::from(141)
        }
        Err(err) => {
            // Messages quote ids and names from input files: never print their control codes.
            let message = format!("{err:#}");
            let shown: Vec<_> = message.lines().map(mixrank::text::escape_control).collect();
            eprintln!("error: {}", shown.join("\n"));
            std::process::ExitCode::FAILURE
        }
    }
}
