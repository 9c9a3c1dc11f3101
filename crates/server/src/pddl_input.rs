//! Reading PDDL sent in a request: parse and check, with faults as `file:line:column`.

use crate::fault::ServiceError;
use pddl::{Diagnostic, Domain, LineIndex, Problem};
use serde_json::{Value, json};

/// The file name diagnostics give the domain text.
pub const DOMAIN_FILE: &str = "domain.pddl";
/// The file name diagnostics give the problem text.
pub const PROBLEM_FILE: &str = "problem.pddl";
/// The file name diagnostics give the plan text.
pub const PLAN_FILE: &str = "plan.txt";

/// One fault as JSON: `{file, line, column, message, text}` where `text` is the
/// `file:line:column: message` line the command-line tools print.
fn diagnostic_json(file: &str, index: &LineIndex<'_>, d: &Diagnostic) -> Value {
    let lc = index.line_col(d.span.start);
    json!({
        "file": file,
        "line": lc.line,
        "column": lc.column,
        "message": d.message,
        "text": format!("{file}:{}:{}: {}", lc.line, lc.column, d.message),
    })
}

/// `422 invalid_pddl` for the faults of one text, in file order, the first in the message.
pub fn invalid_pddl(file: &str, text: &str, diagnostics: &[Diagnostic]) -> ServiceError {
    let index = LineIndex::new(text);
    let mut sorted: Vec<&Diagnostic> = diagnostics.iter().collect();
    sorted.sort_by_key(|d| d.span.start);
    let list: Vec<Value> = sorted
        .iter()
        .map(|d| diagnostic_json(file, &index, d))
        .collect();
    let first = list
        .first()
        .and_then(|d| d.get("text"))
        .and_then(Value::as_str)
        .unwrap_or("invalid PDDL")
        .to_string();
    let message = if list.len() > 1 {
        format!("{first} (and {} more)", list.len() - 1)
    } else {
        first
    };
    ServiceError::Invalid {
        code: "invalid_pddl",
        message,
        details: json!({ "diagnostics": list }),
    }
}

/// Parses and checks a domain.
pub fn domain(text: &str) -> Result<Domain, ServiceError> {
    let domain = pddl::parse_domain(text).map_err(|d| invalid_pddl(DOMAIN_FILE, text, &d.0))?;
    let faults = pddl::check_domain(&domain);
    if !faults.is_empty() {
        return Err(invalid_pddl(DOMAIN_FILE, text, &faults));
    }
    Ok(domain)
}

/// Parses a problem and checks it against `domain`.
pub fn problem(domain: &Domain, text: &str) -> Result<Problem, ServiceError> {
    let problem = pddl::parse_problem(text).map_err(|d| invalid_pddl(PROBLEM_FILE, text, &d.0))?;
    let faults = pddl::check_problem(domain, &problem);
    if !faults.is_empty() {
        return Err(invalid_pddl(PROBLEM_FILE, text, &faults));
    }
    Ok(problem)
}

/// Parses a plan in the IPC format.
pub fn plan(text: &str) -> Result<pddl::Plan, ServiceError> {
    pddl::parse_plan(text).map_err(|d| invalid_pddl(PLAN_FILE, text, &d.0))
}
