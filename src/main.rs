mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    // Before anything else: a restart must not run any of the program twice.
    traco_sumo::learn::blas::reexec_with_fast_kernel();
    // Only speed depends on it; glibc without the settings works as before.
    let _ = traco_sumo::learn::malloc::retain_freed_memory();
    tracing_subscriber::fmt()
        // Colour codes only for a terminal, never in a log file or a pipe.
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = cli::Cli::parse();
    match cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(1)
        }
    }
}
