//! `hpom run SCENARIO [--format table|json] [--timeout SECONDS] [--pddl-dir DIR] [--seqjson DIR]`: a whole HITL session
//! without a person (SPEC §6).
//!
//! Reads the scenario and the library it names (relative to the scenario's folder), runs the
//! seven stages taking each stage's defaults, and prints the final fine plan; with
//! `--telemetry FILE`, then applies the report to the accepted session (reconciliation, and
//! the round planned from it when beyond tolerance) and prints that. Exit 0 when the
//! session ends consistent (accepted), 1 when it waits for revision (infeasible or not
//! consistent within the iteration limit; the report says why), 2 on bad input, 4 when a
//! stage fails.

use crate::input;
use hpom::session::Stage;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Output formats of `hpom run`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum Format {
    /// SPEC §5's table, then iterations, outcome and report.
    Table,
    /// The JSON of the HPOM core issue.
    Json,
}

/// Arguments of `hpom run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// The scenario file (JSON); its `library` is read relative to it.
    scenario: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Wall-clock limit for each planner call, in seconds (the scenario's expansion budget
    /// applies too).
    #[arg(long, default_value_t = 60.0, value_parser = crate::input::positive_seconds)]
    timeout: f64,
    /// Write each iteration's PDDL into this folder: `iteration-N/domain.pddl`,
    /// `problem.pddl` (the standard form, for `hpom validate` or VAL), `plan.txt` (the
    /// planner's plan), `extended-domain.pddl`, `extended-problem.pddl`.
    #[arg(long, value_name = "DIR")]
    pddl_dir: Option<PathBuf>,
    /// After acceptance, apply this telemetry report (JSON: `at`, `completed`, `energy`,
    /// `position`, `heading_deg`; a `revision` key is ignored, so the API's body serves)
    /// and print its reconciliation and the plan from it.
    #[arg(long, value_name = "FILE")]
    telemetry: Option<PathBuf>,
    /// Write the accepted plan's uplink packages as NASA-AMMOS SeqJSON into this folder:
    /// `package-K.seq.json` for each package and `day.seq.json` for the whole day.
    #[arg(long, value_name = "DIR")]
    seqjson: Option<PathBuf>,
}

/// Writes each uplink package, and the day, as SeqJSON under `dir`.
fn write_seqjson(dir: &std::path::Path, name: &str, out: &hpom::RunOutput) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let write = |file: String, v: &serde_json::Value| -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(v).map_err(std::io::Error::other)?;
        std::fs::write(dir.join(file), text + "\n")
    };
    for p in &out.uplink {
        write(
            format!("package-{}.seq.json", p.package),
            &hpom::seqjson::package_sequence(name, out, p),
        )?;
    }
    write(
        "day.seq.json".into(),
        &hpom::seqjson::day_sequence(name, out),
    )
}

/// Reads a telemetry report; `None` after saying why on stderr.
fn read_telemetry(path: &std::path::Path) -> Option<hpom::execution::Telemetry> {
    let src = match input::read(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            return None;
        }
    };
    let mut v: serde_json::Value = match serde_json::from_str(&src.text) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("{}:{}:{}: {e}", src.name, e.line(), e.column());
            return None;
        }
    };
    if let Some(m) = v.as_object_mut() {
        m.remove("revision");
    }
    match serde_json::from_value(v) {
        Ok(t) => Some(t),
        Err(e) => {
            eprintln!("{}: not a telemetry report: {e}", src.name);
            None
        }
    }
}

/// Writes each iteration's problem files and plan under `dir`.
fn write_pddl(dir: &std::path::Path, session: &hpom::Session) -> std::io::Result<()> {
    for rec in &session.history {
        let Some(p) = &rec.problem else { continue };
        let d = dir.join(format!("iteration-{}", rec.iteration));
        std::fs::create_dir_all(&d)?;
        std::fs::write(d.join("domain.pddl"), &p.standard_domain)?;
        std::fs::write(d.join("problem.pddl"), &p.standard_problem)?;
        std::fs::write(d.join("extended-domain.pddl"), &p.extended_domain)?;
        std::fs::write(d.join("extended-problem.pddl"), &p.extended_problem)?;
        if let Some(f) = &rec.fine {
            std::fs::write(d.join("plan.txt"), &f.plan)?;
        }
    }
    Ok(())
}

/// Reads a scenario and the library it names (relative to the scenario's folder) and checks
/// both; `None` after printing every fault, each with its file, on stderr.
pub(crate) fn load_scenario(
    path: &std::path::Path,
) -> Option<(String, hpom::Compiled, hpom::Scenario, hpom::Registry)> {
    let scenario_src = match input::read(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            return None;
        }
    };
    let scenario = match hpom::parse_scenario(&scenario_src.text) {
        Ok(s) => s,
        Err(issues) => {
            for i in &issues.0 {
                eprintln!("{}: {i}", scenario_src.name);
            }
            return None;
        }
    };
    let dir = path.parent().map(PathBuf::from).unwrap_or_default();
    let library_path = dir.join(&scenario.library);
    let library_src = match input::read(&library_path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            return None;
        }
    };
    let registry = hpom::Registry::builtin();
    let (compiled, mut scenario) =
        match hpom::load(&library_src.text, &scenario_src.text, &registry) {
            Ok(x) => x,
            Err(issues) => {
                // Structural faults of either file, or semantic ones of the library, then the
                // scenario's: say which file.
                let lib_ok = hpom::parse_library(&library_src.text)
                    .ok()
                    .and_then(|l| hpom::check_library(&l, &registry).ok())
                    .is_some();
                let file = if lib_ok {
                    &scenario_src.name
                } else {
                    &library_src.name
                };
                for i in &issues.0 {
                    eprintln!("{file}: {i}");
                }
                return None;
            }
        };
    if let Err(e) = input::attach_terrain(&compiled, &mut scenario, &dir, &scenario_src.name) {
        eprintln!("{e}");
        return None;
    }
    Some((scenario_src.name, compiled, scenario, registry))
}

/// Runs `hpom run`.
pub fn run(args: RunArgs) -> ExitCode {
    let Some((name, compiled, scenario, registry)) = load_scenario(&args.scenario) else {
        return ExitCode::from(2);
    };
    let report = match &args.telemetry {
        Some(p) => match read_telemetry(p) {
            Some(t) => Some(t),
            None => return ExitCode::from(2),
        },
        None => None,
    };
    let mut limits = server::compare_runs::SolveLimits::new(
        scenario.settings.planner_expansions,
        Duration::from_secs_f64(args.timeout),
    );
    let mut session = match hpom::run(&compiled, &scenario, &registry, &mut limits) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{name}: {e}");
            return ExitCode::from(2);
        }
    };
    if let (Some(report), Stage::Accepted) = (&report, session.stage) {
        let mut limits = server::compare_runs::SolveLimits::new(
            scenario.settings.planner_expansions,
            Duration::from_secs_f64(args.timeout),
        );
        session = match hpom::run::apply_telemetry(
            &compiled,
            &scenario,
            &registry,
            &session,
            report,
            &mut limits,
        ) {
            Ok(s) => s,
            Err(e) => {
                let file = args.telemetry.as_deref().unwrap_or(&args.scenario);
                eprintln!("{}: {e}", file.display());
                return ExitCode::from(2);
            }
        };
    } else if report.is_some() {
        eprintln!("{name}: the session was not accepted, so the telemetry was not applied");
    }
    if let Some(dir) = &args.pddl_dir
        && let Err(e) = write_pddl(dir, &session)
    {
        eprintln!("{}: {e}", dir.display());
        return ExitCode::from(2);
    }
    let job = hpom::expand::job_of(&compiled.library, &scenario);
    let out = hpom::output(&job, &session);
    if let Some(dir) = &args.seqjson {
        if session.stage != Stage::Accepted {
            eprintln!("{name}: the session was not accepted, so no SeqJSON was written");
        } else if let Err(e) = write_seqjson(dir, &scenario.name, &out) {
            eprintln!("{}: {e}", dir.display());
            return ExitCode::from(2);
        }
    }
    match args.format {
        Format::Table => out!("{}", hpom::render_table(&out)),
        Format::Json => match serde_json::to_string_pretty(&out) {
            Ok(text) => outln!("{text}"),
            Err(e) => {
                eprintln!("cannot print the result: {e}");
                return ExitCode::from(4);
            }
        },
    }
    match session.stage {
        Stage::Accepted => ExitCode::SUCCESS,
        Stage::Failed => ExitCode::from(4),
        _ => ExitCode::from(1),
    }
}
