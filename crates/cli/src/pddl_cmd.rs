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
    /// `file:line:column: message`.
    Check {
        /// The domain file.
        domain: PathBuf,
        /// Problem files to check against the domain.
        problems: Vec<PathBuf>,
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
        PddlCommand::Check { domain, problems } => check(domain, problems),
        PddlCommand::Fmt { file } => fmt(file),
    }
}

/// Reads, parses and checks a domain; prints its faults to stderr.
pub fn load_domain(path: &std::path::Path) -> Option<(Source, Domain)> {
    let src = input::read(path).map_err(|e| eprintln!("{e}")).ok()?;
    let domain = match pddl::parse_domain(&src.text) {
        Ok(d) => d,
        Err(e) => {
            eprint!("{}", e.render(&src.name, &src.text));
            return None;
        }
    };
    let faults = pddl::check_domain(&domain);
    if !faults.is_empty() {
        eprint!("{}", pddl::Diagnostics(faults).render(&src.name, &src.text));
        return None;
    }
    Some((src, domain))
}

/// Reads, parses and checks a problem against `domain`; prints its faults to stderr.
pub fn load_problem(path: &std::path::Path, domain: &Domain) -> Option<pddl::Problem> {
    let src = input::read(path).map_err(|e| eprintln!("{e}")).ok()?;
    let problem = match pddl::parse_problem(&src.text) {
        Ok(p) => p,
        Err(e) => {
            eprint!("{}", e.render(&src.name, &src.text));
            return None;
        }
    };
    let faults = pddl::check_problem(domain, &problem);
    if !faults.is_empty() {
        eprint!("{}", pddl::Diagnostics(faults).render(&src.name, &src.text));
        return None;
    }
    Some(problem)
}

fn check(domain: PathBuf, problems: Vec<PathBuf>) -> ExitCode {
    let Some((dsrc, d)) = load_domain(&domain) else {
        return ExitCode::from(2);
    };
    println!("{}: ok (domain {})", dsrc.name, d.name);
    let mut ok = true;
    for p in &problems {
        match load_problem(p, &d) {
            Some(problem) => println!("{}: ok (problem {})", p.display(), problem.name),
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
        Ok(PddlFile::Domain(d)) => print!("{}", pddl::print_domain(&d)),
        Ok(PddlFile::Problem(p)) => print!("{}", pddl::print_problem(&p)),
        Err(e) => {
            eprint!("{}", e.render(&src.name, &src.text));
            return ExitCode::from(2);
        }
    }
    ExitCode::SUCCESS
}
