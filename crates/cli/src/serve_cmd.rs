//! `hpom serve [--db PATH] [--listen ADDR] ...`: the HTTP service (crate `server`).

use std::process::ExitCode;

/// Runs the service until SIGTERM or SIGINT. Exit 0 after a clean shutdown, 2 for a bad
/// configuration, 1 when the service cannot start or fails.
pub fn run(args: server::ServeArgs) -> ExitCode {
    match server::run_blocking(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e @ server::serve::ServeError::Config(_)) => {
            eprintln!("hpom serve: {e}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("hpom serve: {e}");
            ExitCode::from(1)
        }
    }
}
