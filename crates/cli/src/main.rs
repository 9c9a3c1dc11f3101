//! `hpom`: the one binary of the project (SPEC §6).
//!
//! Each subcommand reads its files, hands the text to the pure crates and maps their results
//! to output and exit codes. Exit codes are part of the interface: 0 success, 1 a negative
//! verdict (plan invalid, awaiting revision), 2 bad input, each fault printed as
//! `file:line:column: message`; 3 a limit reached without a plan (`hpom plan`), 4 a fault
//! of hpom itself. Every subcommand's: docs/cli.md

/// `print!` to stdout that ends the process quietly when stdout is closed (`hpom validate
/// ... | head`), with exit 141 as a shell reports SIGPIPE, where `print!` would panic.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if write!(std::io::stdout(), $($arg)*).is_err() {
            std::process::exit(141);
        }
    }};
}

/// `println!` as [`out!`] is `print!`.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if writeln!(std::io::stdout(), $($arg)*).is_err() {
            std::process::exit(141);
        }
    }};
}

mod bench_cmd;
mod compare_cmd;
mod heap;
mod input;
mod margins_cmd;
mod pddl_cmd;
mod plan_cmd;
mod run_cmd;
mod serve_cmd;
mod validate_cmd;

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
    /// Solve a PDDL 2.1 temporal problem; print the plan in the IPC format on stdout.
    ///
    /// Keeps improving the plan until the time limit (or stops at the first with --first);
    /// each improvement is reported on stderr. Exit 0 solved, 1 proved unsolvable, 2 bad input
    /// (file:line:column on stderr), 3 time or memory limit reached without a plan.
    Plan(plan_cmd::PlanArgs),
    /// Run the planner over benchmark folders and print a table of results with totals.
    ///
    /// Per problem: solved or not, time to the first plan, best value, when it was found, and
    /// whether the printed plan validated.
    Bench(bench_cmd::BenchArgs),
    /// Validate a temporal plan with VAL's semantics (`Validate -t 0.001`).
    ///
    /// Exit 0 valid (prints `Plan valid` and `Value: X`), 1 invalid (prints the first failing
    /// happening and why), 2 bad input (faults as `file:line:column: message` on stderr).
    Validate(validate_cmd::ValidateArgs),
    /// Run a whole HITL planning session from a scenario, taking each stage's defaults.
    ///
    /// Prints the final fine plan as a table (or JSON), the iterations and whether it is
    /// consistent. Exit 0 consistent, 1 awaiting revision, 2 bad input, 4 a stage failed.
    Run(run_cmd::RunArgs),
    /// Monte-Carlo margins of a scenario's accepted fine plan under instruction uncertainty.
    ///
    /// Per behavior: probability of missing its window, of hitting the energy floor, and the
    /// slack's percentiles; then p_success. Exit 0, 1 not accepted, 2 bad input, 4 a stage failed.
    Margins(margins_cmd::MarginsArgs),
    /// Compare every option: each operation with more than one option, run once per option.
    ///
    /// One row per (operation, option): outcome, makespan, energy, link time, iterations,
    /// and why when not accepted; `*` marks the scenario's choice, `best` the accepted one
    /// with the least makespan. Exit 0 rows printed, 2 bad input.
    Compare(compare_cmd::CompareArgs),
    /// Run the HTTP service: REST API under /api/v1, API docs at /api/v1/docs/.
    ///
    /// Stores libraries, jobs, sessions and planning runs in a SQLite file, or in a PostgreSQL
    /// database that several servers may share; options also come from the environment
    /// variables shown. Stops gracefully on SIGTERM or SIGINT.
    Serve(server::ServeArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Pddl(cmd) => pddl_cmd::run(cmd),
        Command::Validate(args) => validate_cmd::run(args),
        Command::Run(args) => run_cmd::run(args),
        Command::Margins(args) => margins_cmd::run(args),
        Command::Compare(args) => compare_cmd::run(args),
        Command::Plan(args) => plan_cmd::run(args),
        Command::Bench(args) => bench_cmd::run(args),
        Command::Serve(args) => serve_cmd::run(args),
    }
}
