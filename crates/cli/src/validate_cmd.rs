//! `hpom validate DOMAIN PROBLEM PLAN`.

use crate::input;
use crate::pddl_cmd::{load_domain, load_problem};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `hpom validate`.
#[derive(clap::Args)]
pub struct ValidateArgs {
    /// The domain file.
    domain: PathBuf,
    /// The problem file.
    problem: PathBuf,
    /// The plan, in the IPC format (`0.000: (action arg ...) [duration]`, one step a line).
    plan: PathBuf,
    /// Tolerance between interfering happenings, in seconds (VAL's `-t`).
    #[arg(short = 't', long, default_value_t = 0.001)]
    tolerance: f64,
}

/// Formats a metric value: rounded to microseconds, trailing zeros dropped.
fn format_value(v: f64) -> String {
    let s = format!("{:.6}", if v == 0.0 { 0.0 } else { v });
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// Runs `hpom validate`: exit 0 valid, 1 invalid, 2 bad input.
pub fn run(args: ValidateArgs) -> ExitCode {
    if !(args.tolerance.is_finite() && args.tolerance > 0.0) {
        eprintln!(
            "--tolerance must be a positive number of seconds, found {}",
            args.tolerance
        );
        return ExitCode::from(2);
    }
    let Some((_, domain)) = load_domain(&args.domain) else {
        return ExitCode::from(2);
    };
    let Some(problem) = load_problem(&args.problem, &domain) else {
        return ExitCode::from(2);
    };
    let src = match input::read(&args.plan) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let plan = match pddl::parse_plan(&src.text) {
        Ok(p) => p,
        Err(e) => {
            eprint!("{}", e.render(&src.name, &src.text));
            return ExitCode::from(2);
        }
    };
    let options = validate::Options {
        tolerance: args.tolerance,
    };
    let report = validate::validate(&domain, &problem, &plan, &options);
    if report.valid {
        outln!("Plan valid");
        outln!(
            "Value: {}",
            format_value(report.value.unwrap_or(report.makespan))
        );
        ExitCode::SUCCESS
    } else {
        outln!("Plan invalid");
        if let Some(f) = &report.failure {
            outln!("{f}");
        }
        ExitCode::from(1)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn values_print_without_float_noise() {
        assert_eq!(super::format_value(66.001 + 20.0), "86.001");
        assert_eq!(super::format_value(-0.0), "0");
        assert_eq!(super::format_value(12.0), "12");
    }
}
