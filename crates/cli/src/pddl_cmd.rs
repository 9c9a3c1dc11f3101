//! `hpom pddl check` and `hpom pddl fmt`.

use crate::input::{self, Source};
use clap::Subcommand;
use pddl::{Domain, PddlFile};
use std::path::PathBuf;
use std::process::ExitCode;

/// The `pddl` subcommands.
#[derive(Subcommand)]
pub enum PddlCommand {
    /// Parse and check a domain and any problems against it.
    ///
    /// Exit 0 when every file is well formed, 2 otherwise; every fault is printed as
    /// `file:line:column: message`. What VAL accepts (a type declared again with another
    /// parent, an object listed with two types) is read as VAL reads it and printed as
    /// `file:line:column: warning: message`, exit 0.
    Check {
        /// The domain file.
        domain: PathBuf,
        /// Problem files to check against the domain.
        problems: Vec<PathBuf>,
        /// Make the warnings errors (exit 2).
        #[arg(long)]
        strict: bool,
    },
    /// Print a domain or problem file in canonical form on stdout.
    ///
    /// Exit 2 (with the faults on stderr) if the file does not parse.
    Fmt {
        /// The domain or problem file.
        file: PathBuf,
    },
}

/// Runs a `pddl` subcommand.
pub fn run(cmd: PddlCommand) -> ExitCode {
    match cmd {
        PddlCommand::Check {
            domain,
            problems,
            strict,
        } => check(domain, problems, strict),
        PddlCommand::Fmt { file } => fmt(file),
    }
}

/// Prints the checker's warnings to stderr as `file:line:column: warning: message`.
fn print_warnings(warnings: Vec<pddl::Diagnostic>, src: &Source) {
    if warnings.is_empty() {
        return;
    }
    let shown = warnings
        .into_iter()
        .map(|d| pddl::Diagnostic::new(d.span, format!("warning: {}", d.message)))
        .collect();
    eprint!("{}", pddl::Diagnostics(shown).render(&src.name, &src.text));
}

/// Adds the parser's leniencies to the checker's: warnings, or faults when `strict`.
fn take_parse_warnings(report: &mut pddl::Report, parsed: Vec<pddl::Diagnostic>, strict: bool) {
    if strict {
        report.errors.extend(parsed);
    } else {
        report.warnings.extend(parsed);
    }
}

/// Reads, parses and checks a domain, reading what VAL reads; prints its faults and
/// warnings to stderr.
pub fn load_domain(path: &std::path::Path) -> Option<(Source, Domain)> {
    load_domain_with(path, false)
}

/// [`load_domain`], with `strict` making the warnings faults.
pub fn load_domain_with(path: &std::path::Path, strict: bool) -> Option<(Source, Domain)> {
    let src = input::read(path).map_err(|e| eprintln!("{e}")).ok()?;
    let (domain, parse_warnings) = match pddl::parse_domain_warned(&src.text) {
        Ok(read) => read,
        Err(e) => {
            eprint!("{}", e.render(&src.name, &src.text));
            return None;
        }
    };
    let mut report = pddl::check_domain_report(&domain, strict);
    take_parse_warnings(&mut report, parse_warnings, strict);
    print_warnings(report.warnings, &src);
    if !report.errors.is_empty() {
        eprint!(
            "{}",
            pddl::Diagnostics(report.errors).render(&src.name, &src.text)
        );
        return None;
    }
    Some((src, domain))
}

/// Reads, parses and checks a problem against `domain`, reading what VAL reads; prints
/// its faults and warnings to stderr.
pub fn load_problem(path: &std::path::Path, domain: &Domain) -> Option<pddl::Problem> {
    load_problem_with(path, domain, false)
}

/// [`load_problem`], with `strict` making the warnings faults.
pub fn load_problem_with(
    path: &std::path::Path,
    domain: &Domain,
    strict: bool,
) -> Option<pddl::Problem> {
    let src = input::read(path).map_err(|e| eprintln!("{e}")).ok()?;
    let (problem, parse_warnings) = match pddl::parse_problem_warned(&src.text) {
        Ok(read) => read,
        Err(e) => {
            eprint!("{}", e.render(&src.name, &src.text));
            return None;
        }
    };
    let mut report = pddl::check_problem_report(domain, &problem, strict);
    take_parse_warnings(&mut report, parse_warnings, strict);
    print_warnings(report.warnings, &src);
    if !report.errors.is_empty() {
        eprint!(
            "{}",
            pddl::Diagnostics(report.errors).render(&src.name, &src.text)
        );
        return None;
    }
    Some(problem)
}

fn check(domain: PathBuf, problems: Vec<PathBuf>, strict: bool) -> ExitCode {
    let Some((dsrc, d)) = load_domain_with(&domain, strict) else {
        return ExitCode::from(2);
    };
    outln!("{}: ok (domain {})", dsrc.name, d.name);
    let mut ok = true;
    for p in &problems {
        match load_problem_with(p, &d, strict) {
            Some(problem) => outln!("{}: ok (problem {})", p.display(), problem.name),
            None => ok = false,
        }
    }
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    }
}

fn fmt(file: PathBuf) -> ExitCode {
    let src = match input::read(&file) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    match pddl::parse_any(&src.text) {
        Ok(PddlFile::Domain(d)) => out!("{}", pddl::print_domain(&d)),
        Ok(PddlFile::Problem(p)) => out!("{}", pddl::print_problem(&p)),
        Err(e) => {
            eprint!("{}", e.render(&src.name, &src.text));
            return ExitCode::from(2);
        }
    }
    ExitCode::SUCCESS
}
