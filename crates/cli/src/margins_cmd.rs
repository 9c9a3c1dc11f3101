//! `hpom margins SCENARIO [--samples N] [--seed S] [--spread X] [--format table|json]`: the
//! Monte-Carlo margins of the accepted fine plan (issue 13; the model is in
//! [`hpom::margins`]).
//!
//! Runs the scenario as `hpom run` does (with the scenario's planner budget), then draws the
//! samples over the uncertainty of the accepted fine plan executed as scheduled. Exit 0 with
//! the margins, 1 when the session is not accepted (nothing to measure), 2 on bad input, 4
//! when a stage fails.

use crate::input;
use hpom::margins::{MarginsOptions, margins, render_table};
use hpom::session::Stage;
use std::path::PathBuf;
use std::process::ExitCode;

/// Output formats of `hpom margins`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum Format {
    /// One row per behavior, then `p_success`.
    Table,
    /// `{"samples", "seed", "spread", "p_success", "behaviors": [...]}`.
    Json,
}

/// Arguments of `hpom margins`.
#[derive(clap::Args)]
pub struct MarginsArgs {
    /// The scenario file (JSON); its `library` is read relative to it.
    scenario: PathBuf,
    /// Number of samples (1 to 10,000,000).
    #[arg(long, default_value_t = 10_000)]
    samples: u32,
    /// Seed of the PRNG (ChaCha8): one seed, one result.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Scales every instruction's spread (0: none, 1: the library's).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    spread: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// Runs `hpom margins`.
pub fn run(args: MarginsArgs) -> ExitCode {
    let options = MarginsOptions {
        samples: args.samples,
        seed: args.seed,
        spread: args.spread,
    };
    // Refuse bad options before the (longer) session runs.
    if args.samples == 0 || args.samples > hpom::margins::MAX_SAMPLES {
        eprintln!(
            "--samples must be from 1 to {}, found {}",
            hpom::margins::MAX_SAMPLES,
            args.samples
        );
        return ExitCode::from(2);
    }
    if !(args.spread.is_finite() && args.spread >= 0.0) {
        eprintln!("--spread must be a number ≥ 0, found {}", args.spread);
        return ExitCode::from(2);
    }
    let scenario_src = match input::read(&args.scenario) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let scenario = match hpom::parse_scenario(&scenario_src.text) {
        Ok(s) => s,
        Err(issues) => {
            for i in &issues.0 {
                eprintln!("{}: {i}", scenario_src.name);
            }
            return ExitCode::from(2);
        }
    };
    let dir = args
        .scenario
        .parent()
        .map(PathBuf::from)
        .unwrap_or_default();
    let library_src = match input::read(&dir.join(&scenario.library)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let registry = hpom::Registry::builtin();
    let (compiled, mut scenario) =
        match hpom::load(&library_src.text, &scenario_src.text, &registry) {
            Ok(x) => x,
            Err(issues) => {
                for i in &issues.0 {
                    eprintln!("{} / {}: {i}", library_src.name, scenario_src.name);
                }
                return ExitCode::from(2);
            }
        };
    if let Err(e) = input::attach_terrain(&compiled, &mut scenario, &dir, &scenario_src.name) {
        eprintln!("{e}");
        return ExitCode::from(2);
    }
    let session = match hpom::run_with_budget(&compiled, &scenario, &registry) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{}: {e}", scenario_src.name);
            return ExitCode::from(2);
        }
    };
    let fine = match (session.stage, session.round.fine()) {
        (Stage::Accepted, Some(fine)) => fine,
        (Stage::Failed, _) => {
            eprintln!(
                "{}: a stage failed: {}",
                scenario_src.name,
                session
                    .failure
                    .as_ref()
                    .map_or_else(|| "unknown".into(), ToString::to_string)
            );
            return ExitCode::from(4);
        }
        _ => {
            eprintln!(
                "{}: the session is not accepted (it awaits revision: `hpom run` says why), so there is no plan to measure",
                scenario_src.name
            );
            return ExitCode::from(1);
        }
    };
    let job = hpom::expand::job_of(&compiled.library, &scenario);
    let m = match margins(&compiled.library, &job, fine, &options) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    match args.format {
        Format::Table => out!("{}", render_table(&m)),
        Format::Json => match serde_json::to_string_pretty(&m) {
            Ok(text) => outln!("{text}"),
            Err(e) => {
                eprintln!("cannot print the result: {e}");
                return ExitCode::from(4);
            }
        },
    }
    ExitCode::SUCCESS
}
