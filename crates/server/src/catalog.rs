//! The stored documents: library versions and jobs, checked by the HPOM core before they
//! are stored (every fault with its JSON pointer) and immutable afterwards.

use crate::config::Config;
use crate::fault::ServiceError;
use crate::limits::PlanLimits;
use serde_json::Value;
use store::{Created, Job, Library, NewJob, NewLibrary, Store, StoreError};

/// A job to create: the library's name and version, its name, scenario and limits.
pub struct JobInput {
    /// The library version it runs over: name and version.
    pub library: (String, String),
    /// Its name, if any.
    pub name: Option<String>,
    /// The scenario document.
    pub scenario: Value,
    /// The planner limits.
    pub limits: PlanLimits,
}

/// Stores library version `version` (default `1`) of the document `body`, checked within
/// `limits`. The same document again is [`Created::Existing`]; another document under an
/// existing name and version is `library_version_exists`.
pub async fn store_library(
    store: &Store,
    limits: &hpom::check::Limits,
    body: Value,
    version: Option<&str>,
) -> Result<Created<Library>, ServiceError> {
    let (name, version) = check_document(&body, version, limits)?;
    Ok(store
        .create_library(NewLibrary {
            name,
            version,
            body,
        })
        .await?)
}

/// Creates a job after checking its limits against the server's and its scenario against
/// the library version it names (`unknown_library` when there is none).
pub async fn create_job(
    store: &Store,
    config: &Config,
    input: JobInput,
) -> Result<Job, ServiceError> {
    input.limits.check("/limits", config.max_plan_seconds)?;
    input.limits.check_planners("/limits", &config.planners)?;
    let (name, version) = &input.library;
    let lib = match store.find_library(name, version).await {
        Ok(lib) => lib,
        Err(StoreError::NotFound { .. }) => {
            return Err(ServiceError::invalid_field(
                "unknown_library",
                "/library",
                format!("no library {name} version {version} is stored"),
            ));
        }
        Err(e) => return Err(e.into()),
    };
    let (compiled, scenario) = check_scenario(
        &lib.body,
        &input.scenario,
        &config.stored_document_limits(),
        &config.document_limits,
    )?;
    // The rasters it names must be stored terrains that fit its map.
    crate::terrains::attach_stored(store, config.terrain_limits, compiled, scenario).await?;
    let limits = serde_json::to_value(&input.limits)
        .map_err(|e| ServiceError::Internal(format!("limits to JSON: {e}")))?;
    Ok(store
        .create_job(NewJob {
            library: lib.id,
            name: input.name,
            scenario: input.scenario,
            limits,
        })
        .await?)
}

/// Turns the HPOM core's faults into a 422 with every JSON pointer, under `prefix`.
pub fn issues_error(code: &'static str, prefix: &str, issues: &hpom::Issues) -> ServiceError {
    let errors: Vec<Value> = issues
        .0
        .iter()
        .map(
            |i| serde_json::json!({"path": format!("{prefix}{}", i.pointer), "message": i.message}),
        )
        .collect();
    let first = issues
        .0
        .first()
        .map(|i| format!("{prefix}{}: {}", i.pointer, i.message))
        .unwrap_or_default();
    ServiceError::Invalid {
        code,
        message: format!("{} fault(s); first: {first}", issues.0.len()),
        details: serde_json::json!({ "errors": errors }),
    }
}

/// Checks a library document with the HPOM core within `limits` (every fault, with its
/// JSON pointer; a limit exceeded is named, e.g. `max_instructions`) and returns the
/// compiled library.
pub fn compile_library(
    body: &Value,
    limits: &hpom::check::Limits,
) -> Result<hpom::Compiled, ServiceError> {
    let text = body.to_string();
    let lib = hpom::check::parse_library_with(&text, limits)
        .map_err(|i| issues_error("invalid_library", "", &i))?;
    hpom::check::check_library_with(&lib, &hpom::Registry::builtin(), limits)
        .map_err(|i| issues_error("invalid_library", "", &i))
}

/// Checks a library document within `limits` and returns its name and the version to store
/// it under.
pub fn check_document(
    body: &Value,
    version: Option<&str>,
    limits: &hpom::check::Limits,
) -> Result<(String, String), ServiceError> {
    if !body.is_object() {
        return Err(ServiceError::invalid_field(
            "invalid_library",
            "",
            "a library is a JSON object",
        ));
    }
    let compiled = compile_library(body, limits)?;
    let name = compiled.library.name.clone();
    // NUL: PostgreSQL text cannot hold it, so neither backend takes it.
    if name.trim().is_empty() || name.chars().count() > 200 || name.contains('\0') {
        return Err(ServiceError::invalid_field(
            "invalid_library",
            "/name",
            "must be a non-empty string of at most 200 characters, without NUL",
        ));
    }
    let version = version.unwrap_or("1").to_string();
    if version.trim().is_empty() || version.chars().count() > 100 || version.contains('\0') {
        return Err(ServiceError::invalid_field(
            "invalid_query",
            "?version",
            "must be a non-empty string of at most 100 characters, without NUL",
        ));
    }
    Ok((name, version))
}

/// Checks a scenario within `limits` against a stored library (read within `stored`) with
/// the HPOM core; returns the compiled library and the scenario (its rasters not read:
/// [`crate::terrains::attach_stored`]).
pub fn check_scenario(
    library: &Value,
    scenario: &Value,
    stored: &hpom::check::Limits,
    limits: &hpom::check::Limits,
) -> Result<(hpom::Compiled, hpom::Scenario), ServiceError> {
    let compiled = compile_library(library, stored)
        .map_err(|e| ServiceError::Internal(format!("a stored library does not check: {e}")))?;
    let sc = hpom::check::parse_scenario_with(&scenario.to_string(), limits)
        .map_err(|i| issues_error("invalid_scenario", "/scenario", &i))?;
    hpom::check_scenario(&sc, &compiled.library)
        .map_err(|i| issues_error("invalid_scenario", "/scenario", &i))?;
    Ok((compiled, sc))
}
