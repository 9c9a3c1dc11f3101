//! `hpom compare SCENARIO [--format table|json] [--timeout SECONDS]`: every option of every
//! operation that has more than one, each run through the whole loop as `hpom run` does.
//!
//! The cases run in parallel, one thread per core, each solve with its own planner limits
//! (the scenario's expansion budget and the wall-clock `--timeout`, as `hpom run` applies
//! them). Every operation's current choice runs the scenario itself, once. Exit 0 when the
//! rows are printed, 2 on bad input.

use crate::run_cmd::{Format, load_scenario};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Arguments of `hpom compare`.
#[derive(clap::Args)]
pub struct CompareArgs {
    /// The scenario file (JSON); its `library` is read relative to it.
    scenario: PathBuf,
    /// Output format: the table, or `{"rows": [...]}`.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Wall-clock limit for each planner call, in seconds (the scenario's expansion budget
    /// applies too).
    #[arg(long, default_value_t = 60.0, value_parser = crate::input::positive_seconds)]
    timeout: f64,
}

/// Runs `hpom compare`.
pub fn run(args: CompareArgs) -> ExitCode {
    let Some((name, compiled, scenario, registry)) = load_scenario(&args.scenario) else {
        return ExitCode::from(2);
    };
    let cases = match hpom::compare::cases(&compiled, &scenario) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("{name}: {e}");
            return ExitCode::from(2);
        }
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let started = Instant::now();
    let rows = server::compare_runs::run_cases(
        &compiled,
        &registry,
        &cases,
        Duration::from_secs_f64(args.timeout),
        threads,
    );
    let elapsed = started.elapsed();
    let n = rows.len();
    match args.format {
        Format::Table => {
            out!("{}", hpom::compare::render_table(&rows));
            if rows.is_empty() {
                outln!("no operation of {name} has more than one option");
            }
        }
        Format::Json => match serde_json::to_string_pretty(&hpom::compare::Comparison { rows }) {
            Ok(text) => outln!("{text}"),
            Err(e) => {
                eprintln!("cannot print the result: {e}");
                return ExitCode::from(4);
            }
        },
    }
    eprintln!(
        "{n} rows, {} runs on {threads} thread(s) in {:.2} s",
        cases
            .iter()
            .filter(|c| !c.current)
            .count()
            .saturating_add(usize::from(cases.iter().any(|c| c.current))),
        elapsed.as_secs_f64()
    );
    ExitCode::SUCCESS
}
