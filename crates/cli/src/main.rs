//! `hpom`: the one binary of the project (SPEC §6).
//!
//! Each subcommand reads its files, hands the text to the pure crates and maps their results
//! to output and exit codes. Exit codes are part of the interface: 0 success, 1 a negative
//! verdict (plan invalid), 2 bad input, each fault printed as `file:line:column: message`.

mod input;
mod pddl_cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// hpom: planning for teleoperated planetary rovers.
///
/// PDDL 2.1 temporal tools (check, format, validate) of the hierarchical plan object model
/// service. Exit codes: 0 success, 1 negative verdict, 2 bad input.
#[derive(Parser)]
#[command(name = "hpom", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Work with PDDL files: check them, print them in canonical form.
    #[command(subcommand)]
    Pddl(pddl_cmd::PddlCommand),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Pddl(cmd) => pddl_cmd::run(cmd),
    }
}
