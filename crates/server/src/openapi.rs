//! The OpenAPI description, generated from the handlers' annotations. `api/openapi.yaml` at
//! the workspace root is this, checked in; a test fails when it is not current (run the
//! tests with `HPOM_UPDATE_OPENAPI=1` to rewrite it).

use crate::api;
use crate::error::Problem;
use crate::planning::PlanLimits;
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::{Modify, OpenApi};

/// The API description.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "hpom",
        description = "Planning service for teleoperated planetary rovers. Every error has the \
            body {code, message, details}. Authentication: `Authorization: Bearer KEY` with a \
            key of role viewer (read, validate), operator (plan, jobs) or admin (libraries); \
            a server without configured keys accepts every request and listens on loopback only.",
        license(name = "Apache-2.0"),
    ),
    paths(
        api::health::healthz,
        api::health::readyz,
        api::libraries::create,
        api::libraries::list,
        api::libraries::get,
        api::jobs::create,
        api::jobs::list,
        api::jobs::get,
        api::plan::create,
        api::plan::list,
        api::plan::get,
        api::plan::cancel,
        api::plan::events,
        api::validate::validate,
        api::sessions::create_for_job,
        api::sessions::list_for_job,
        api::sessions::create,
        api::sessions::get,
        api::sessions::act,
        api::compare::compare,
        api::compare::latest,
        api::sessions::iterations,
        api::sessions::iteration,
        api::sessions::artifact,
        api::timeline::get,
        api::diff::get,
        api::margins::get,
        api::execution::signoff,
        api::execution::telemetry,
        api::execution::reconciliation,
        api::sessions::commands,
        api::sessions::commands_csv,
        api::sessions::events,
    ),
    components(schemas(Problem, PlanLimits)),
    modifiers(&Bearer),
    tags(
        (name = "health", description = "Liveness and readiness"),
        (name = "libraries", description = "HPOM domain libraries (immutable versions)"),
        (name = "jobs", description = "Scenarios to plan"),
        (name = "sessions", description = "HITL sessions: the HPOM state machine, iterations, artifacts, command sequences"),
        (name = "planning", description = "Direct planning and validation of PDDL"),
    )
)]
pub struct ApiDoc;

struct Bearer;

impl Modify for Bearer {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build()),
        );
    }
}

/// The description as YAML, as checked in at `api/openapi.yaml`.
pub fn yaml() -> Result<String, String> {
    ApiDoc::openapi().to_yaml().map_err(|e| e.to_string())
}
