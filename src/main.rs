//! The `mixrank` binary: parse the command line and dispatch to the library. The command line
//! ([`cli`]) and what each subcommand does ([`commands`]) live here, behind the binary; all the
//! work is in the `mixrank` library.

mod cli;
mod commands;

use clap::Parser;

fn main() -> std::process::ExitCode {
    quiet_on_closed_pipes();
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

/// A note on stderr that meets a closed pipe (`mixrank merge ... 2>&1 | head`) panics inside
/// `eprintln!`; end such a run as `out!` does a closed stdout: quietly, with SIGPIPE's status.
fn quiet_on_closed_pipes() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to std") && message.contains("Broken pipe") {
            std::process::exit(141);
        }
        default(info);
    }));
}
