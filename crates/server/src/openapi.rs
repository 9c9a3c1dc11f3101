//! The OpenAPI description, generated from the handlers' annotations and then completed by
//! conventions that hold for every operation ([`document`]). `api/openapi.yaml` at the
//! workspace root is the description for the default configuration, checked in; a test fails
//! when it is not current (run the tests with `HPOM_UPDATE_OPENAPI=1` to rewrite it). The
//! served `/api/v1/openapi.json` is the description for the running configuration.
//!
//! The document is the contract Schemathesis holds the server to: every status the server
//! can answer is documented (the `401`/`403`, `400`/`413`/`415` answers every secured or
//! body-taking operation shares are added here, see [`auth::authenticate`]), and links join
//! each operation that returns a resource ([`PRODUCERS`]) to those under it and those whose
//! body names it ([`REFERENCES`]).
//!
//! The document is also shaped for code generators ([`generators`]): the same instances
//! allowed and refused, in forms that generated clients take whole.
//!
//! Design: docs/design/server.md (the OpenAPI document as the contract),
//! docs/design/openapi-for-generators.md
//!
//! [`auth::authenticate`]: crate::auth::authenticate

use crate::api;
use crate::config::Config;
use crate::error::Problem;
use crate::limits::PlanLimits;
use serde_json::{Map, Value, json};
use utoipa::openapi::schema::Schema;
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::openapi::{Ref, RefOr};
use utoipa::{Modify, OpenApi};

pub mod generators;

/// The API description as the handlers' annotations give it; [`document`] completes it.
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
        api::audit::list,
        api::sessions::list,
        api::terrains::create,
        api::terrains::get,
        api::terrains::elevation,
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
        api::uplink::get,
        api::uplink::package_seqjson,
        api::uplink::day_seqjson,
        api::sessions::events,
        api::stages::list,
    ),
    components(schemas(Problem, PlanLimits)),
    modifiers(&Bearer),
    tags(
        (name = "health", description = "Liveness and readiness"),
        (name = "libraries", description = "HPOM domain libraries (immutable versions)"),
        (name = "jobs", description = "Scenarios to plan"),
        (name = "audit", description = "The audit trail: who did what, in order"),
        (name = "terrains", description = "GeoTIFF DEMs and hazard masks that scenarios name as terrain:ID"),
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

/// The name of the scenario document's schema among the components.
const SCENARIO: &str = "hpom.Scenario";
/// The name of the library document's schema among the components.
const LIBRARY: &str = "hpom.Library";

/// The schema of a job's `scenario` (for `#[schema(schema_with = ...)]`): the HPOM core's
/// scenario schema, which [`document`] adds to the components.
pub fn scenario_ref() -> RefOr<Schema> {
    Ref::new(format!("#/components/schemas/{SCENARIO}")).into()
}

/// The schema of an operator's value (a parameter or a branch setting): the HPOM core's
/// `Value` (a boolean, a number, a string, a point or a list of them).
pub fn value_ref() -> RefOr<Schema> {
    Ref::new("#/components/schemas/hpom.Value").into()
}

/// The schema of `set_operations`' list: the scenario's planned operations.
pub fn planned_operations_ref() -> RefOr<Schema> {
    utoipa::openapi::schema::ArrayBuilder::new()
        .items(Ref::new("#/components/schemas/hpom.PlannedOperation"))
        .into()
}

/// An operation that returns a resource, and where in its body the resource is.
#[derive(Clone, Copy, Debug)]
pub struct Producer {
    /// The operation's id.
    pub operation: &'static str,
    /// The status of the response that has it.
    pub status: &'static str,
    /// The resource's path template; the links go to every operation at it or under it.
    pub resource: &'static str,
    /// The JSON pointer of the resource's id in the body.
    pub id: &'static str,
    /// The JSON pointer of its `revision` in the body, for resources that have one: passed
    /// to the request bodies of the linked operations that take a `revision`.
    pub revision: Option<&'static str>,
    /// The JSON pointer of the resource's latest iteration, for resources that have them:
    /// passed as the `{n}` of the linked operations that take one.
    pub iteration: Option<&'static str>,
}

const fn producer(
    operation: &'static str,
    status: &'static str,
    resource: &'static str,
    id: &'static str,
) -> Producer {
    Producer {
        operation,
        status,
        resource,
        id,
        revision: None,
        iteration: None,
    }
}

/// A producer of sessions, found at `at` in its body (`""` for the body itself). Only the
/// reads (`reads_iteration`) pass the session's iteration as `{n}`: a session just created
/// or moved by an action may have none yet (iteration 0), and a link from a create promises
/// that what it names exists.
const fn session(
    operation: &'static str,
    status: &'static str,
    at: &'static str,
    reads_iteration: bool,
) -> Producer {
    let (id, revision, iteration) = match at.len() {
        0 => ("/id", "/revision", "/iteration"),
        _ => ("/items/0/id", "/items/0/revision", "/items/0/iteration"),
    };
    Producer {
        operation,
        status,
        resource: SESSION_PATH,
        id,
        revision: Some(revision),
        iteration: if reads_iteration {
            Some(iteration)
        } else {
            None
        },
    }
}

const LIBRARY_PATH: &str = "/api/v1/libraries/{id}";
const JOB_PATH: &str = "/api/v1/jobs/{id}";
const TERRAIN_PATH: &str = "/api/v1/terrains/{id}";
const RUN_PATH: &str = "/api/v1/plan/{id}";
const SESSION_PATH: &str = "/api/v1/sessions/{id}";

/// The operations that return a resource (created, listed or changed), for the links. A new
/// operation under one of these resource paths is linked from them without being listed
/// here; a new kind of resource adds its producers.
pub const PRODUCERS: &[Producer] = &[
    producer("create_library", "201", LIBRARY_PATH, "/id"),
    producer("create_library", "200", LIBRARY_PATH, "/id"),
    producer("list_libraries", "200", LIBRARY_PATH, "/items/0/id"),
    producer("create_job", "201", JOB_PATH, "/id"),
    producer("list_jobs", "200", JOB_PATH, "/items/0/id"),
    producer("create_terrain", "201", TERRAIN_PATH, "/id"),
    producer("create_terrain", "200", TERRAIN_PATH, "/id"),
    producer("create_planning_run", "202", RUN_PATH, "/id"),
    producer("list_planning_runs", "200", RUN_PATH, "/items/0/id"),
    session("create_session", "201", "", false),
    session("create_job_session", "201", "", false),
    session("session_action", "200", "", false),
    session("get_session", "200", "", true),
    session("list_job_sessions", "200", "/items/0", true),
];

const METHODS: [&str; 8] = [
    "get", "put", "post", "delete", "options", "head", "patch", "trace",
];

/// The complete description for `config`: the annotations, the conventions of the module
/// docs, the HPOM document schemas and the configured limits.
pub fn document(config: &Config) -> Value {
    let mut doc = serde_json::to_value(ApiDoc::openapi()).unwrap_or(Value::Null);
    add_hpom_schemas(&mut doc);
    generators::shape(&mut doc);
    non_nullable_parameters(&mut doc);
    add_common_responses(&mut doc);
    add_links(&mut doc);
    if let Some(t) = doc.pointer_mut("/components/schemas/PlanLimits/properties/timeout_seconds")
        && let Some(t) = t.as_object_mut()
    {
        t.insert("maximum".into(), json!(config.max_plan_seconds));
    }
    doc
}

/// The description for the default configuration as YAML, as checked in at
/// `api/openapi.yaml`.
pub fn yaml() -> Result<String, String> {
    yaml_serde::to_string(&document(&Config::new("hpom.db"))).map_err(|e| e.to_string())
}

/// Every operation of the document: its path, method and object.
fn operations_mut(doc: &mut Value) -> Vec<(String, &'static str, &mut Map<String, Value>)> {
    let mut out = Vec::new();
    let Some(paths) = doc.get_mut("paths").and_then(Value::as_object_mut) else {
        return out;
    };
    for (path, item) in paths.iter_mut() {
        let Some(item) = item.as_object_mut() else {
            continue;
        };
        for (method, op) in item.iter_mut() {
            if let Some(m) = METHODS.iter().find(|m| **m == method.as_str())
                && let Some(op) = op.as_object_mut()
            {
                out.push((path.clone(), *m, op));
            }
        }
    }
    out
}

/// The shared error responses, under `components/responses`, each a [`Problem`].
fn common_responses() -> Value {
    let problem = |description: &str| {
        json!({
            "description": description,
            "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Problem"}}},
        })
    };
    let mut unauthorized = problem("No valid API key (code unauthorized)");
    unauthorized["headers"] = json!({
        "www-authenticate": {"description": "Always `Bearer`", "schema": {"type": "string"}},
    });
    json!({
        "BadRequest": problem(
            "The request does not parse: malformed JSON (code malformed_json), a path \
             parameter (invalid_id), a query (invalid_query) or a Last-Event-ID \
             (invalid_last_event_id) that does not parse or is out of range"
        ),
        "Unauthorized": unauthorized,
        "Forbidden": problem("The key's role may not do this (code forbidden, details.required and details.role)"),
        "PayloadTooLarge": problem("The body is over the server's limit (code payload_too_large, details.limit)"),
        "UnsupportedMediaType": problem("The body is not JSON (code unsupported_media_type)"),
    })
}

/// Adds the responses that follow from an operation's shape (the module docs), keeping any
/// the operation documents itself.
fn add_common_responses(doc: &mut Value) {
    if let Some(components) = doc.get_mut("components").and_then(Value::as_object_mut) {
        let responses = components.entry("responses").or_insert_with(|| json!({}));
        if let (Some(responses), Value::Object(common)) =
            (responses.as_object_mut(), common_responses())
        {
            for (name, r) in common {
                responses.entry(name).or_insert(r);
            }
        }
    }
    for (_, _, op) in operations_mut(doc) {
        let secured = op
            .get("security")
            .and_then(Value::as_array)
            .is_some_and(|s| !s.is_empty());
        let has_body = op.contains_key("requestBody");
        let has_params = op
            .get("parameters")
            .and_then(Value::as_array)
            .is_some_and(|p| !p.is_empty());
        let mut add = |status: &str, name: &str| {
            if let Some(responses) = op.get_mut("responses").and_then(Value::as_object_mut) {
                responses
                    .entry(status)
                    .or_insert_with(|| json!({"$ref": format!("#/components/responses/{name}")}));
            }
        };
        if has_body || has_params {
            add("400", "BadRequest");
        }
        if secured {
            add("401", "Unauthorized");
            add("403", "Forbidden");
        }
        if has_body {
            add("413", "PayloadTooLarge");
            add("415", "UnsupportedMediaType");
        }
    }
}

/// Drops `null` from the types of parameters: a path, query or header parameter has no JSON
/// null (an optional one is left out), and a client taking the document's word would send
/// the text `null`, which no parameter parses.
fn non_nullable_parameters(doc: &mut Value) {
    for (_, _, op) in operations_mut(doc) {
        let Some(params) = op.get_mut("parameters").and_then(Value::as_array_mut) else {
            continue;
        };
        for p in params {
            let Some(Value::Array(types)) = p.pointer_mut("/schema/type") else {
                continue;
            };
            types.retain(|t| t != "null");
            if let [only] = types.as_slice() {
                let only = only.clone();
                if let Some(schema) = p.get_mut("schema") {
                    schema["type"] = only;
                }
            }
        }
    }
}

/// Whether the operation at `path` lies at or under `resource` and takes its `{id}`.
fn under(resource: &str, path: &str) -> bool {
    path == resource
        || path
            .strip_prefix(resource)
            .is_some_and(|rest| rest.starts_with('/'))
}

/// Whether the operation's JSON request body has a `revision` property (directly or in the
/// component it references).
fn takes_revision(components: &Value, op: &Map<String, Value>) -> bool {
    body_has(components, op, "revision")
}

/// Whether the operation's JSON request body has the property `name` (directly or in the
/// component it references).
fn body_has(components: &Value, op: &Map<String, Value>, name: &str) -> bool {
    let Some(schema) = op
        .get("requestBody")
        .and_then(|b| b.pointer("/content/application~1json/schema"))
    else {
        return false;
    };
    let schema = match schema.get("$ref").and_then(Value::as_str) {
        Some(r) => r
            .strip_prefix("#/components/schemas/")
            .and_then(|name| components.get("schemas").and_then(|s| s.get(name)))
            .unwrap_or(&Value::Null),
        None => schema,
    };
    schema
        .get("properties")
        .and_then(|p| p.get(name))
        .is_some_and(|p| !p.is_null())
}

/// The request-body properties that name a resource by its id: an operation whose body has
/// one is linked from the resource's producers with the id in that property.
pub const REFERENCES: &[(&str, &str)] = &[(JOB_PATH, "job_id")];

/// Adds the links of [`PRODUCERS`] to their responses.
fn add_links(doc: &mut Value) {
    let components = doc.get("components").cloned().unwrap_or(Value::Null);
    // The targets of each resource: (resource, operation id, takes a revision, takes `{n}`).
    let mut targets: Vec<(&'static str, String, bool, bool)> = Vec::new();
    for (path, _, op) in operations_mut(doc) {
        let Some(id) = op.get("operationId").and_then(Value::as_str) else {
            continue;
        };
        for resource in PRODUCERS.iter().map(|p| p.resource) {
            if under(resource, &path) && !targets.iter().any(|t| t.0 == resource && t.1 == id) {
                let n = path.contains("/{n}");
                targets.push((resource, id.to_string(), takes_revision(&components, op), n));
            }
        }
    }
    // The operations that name a resource in their body: (resource, operation id, property).
    let mut by_reference: Vec<(&'static str, String, &'static str)> = Vec::new();
    for (_, _, op) in operations_mut(doc) {
        let Some(id) = op.get("operationId").and_then(Value::as_str) else {
            continue;
        };
        for (resource, property) in REFERENCES {
            if body_has(&components, op, property) {
                by_reference.push((resource, id.to_string(), property));
            }
        }
    }
    for (_, _, op) in operations_mut(doc) {
        let Some(id) = op
            .get("operationId")
            .and_then(Value::as_str)
            .map(String::from)
        else {
            continue;
        };
        for p in PRODUCERS.iter().filter(|p| p.operation == id) {
            let Some(response) = op
                .get_mut("responses")
                .and_then(|r| r.get_mut(p.status))
                .and_then(Value::as_object_mut)
            else {
                continue;
            };
            let links = response.entry("links").or_insert_with(|| json!({}));
            let Some(links) = links.as_object_mut() else {
                continue;
            };
            for (_, target, revision, n) in targets.iter().filter(|t| t.0 == p.resource) {
                // A read links to itself only to follow what it returns, not the same id.
                if *target == id && !*revision {
                    continue;
                }
                let mut link = json!({
                    "operationId": target,
                    "parameters": {"path.id": format!("$response.body#{}", p.id)},
                });
                if let (true, Some(rev)) = (*revision, p.revision) {
                    link["requestBody"] = json!({"revision": format!("$response.body#{rev}")});
                }
                if let (true, Some(it)) = (*n, p.iteration) {
                    link["parameters"]["path.n"] = json!(format!("$response.body#{it}"));
                }
                links.insert(target.clone(), link);
            }
            for (_, target, property) in by_reference.iter().filter(|t| t.0 == p.resource) {
                links.insert(
                    target.clone(),
                    json!({
                        "operationId": target,
                        "requestBody": {*property: format!("$response.body#{}", p.id)},
                    }),
                );
            }
        }
    }
}

/// Rewrites every `$ref` to `#/$defs/NAME` in `v` into the component `names[NAME]`.
fn rewrite_refs(v: &mut Value, names: &std::collections::BTreeMap<String, String>) {
    match v {
        Value::Object(m) => {
            if let Some(Value::String(r)) = m.get_mut("$ref")
                && let Some(name) = r.strip_prefix("#/$defs/")
                && let Some(component) = names.get(name)
            {
                *r = format!("#/components/schemas/{component}");
            }
            for x in m.values_mut() {
                rewrite_refs(x, names);
            }
        }
        Value::Array(a) => a.iter_mut().for_each(|x| rewrite_refs(x, names)),
        _ => {}
    }
}

/// Adds the HPOM core's JSON Schemas of libraries and scenarios as components (each
/// definition `hpom.NAME`, or `hpom.DOC.NAME` when the two documents define a name
/// differently) and makes library creation's body the library schema.
fn add_hpom_schemas(doc: &mut Value) {
    let mut components: Map<String, Value> = Map::new();
    for (root_name, mut root) in [
        (LIBRARY, hpom::library_schema()),
        (SCENARIO, hpom::scenario_schema()),
    ] {
        let Some(obj) = root.as_object_mut() else {
            continue;
        };
        obj.remove("$schema");
        let defs = match obj.remove("$defs") {
            Some(Value::Object(d)) => d,
            _ => Map::new(),
        };
        // Shared names first; a definition the other document has differently (compared
        // with its references rewritten alike) gets a name of its own.
        let shared: std::collections::BTreeMap<String, String> = defs
            .keys()
            .map(|name| (name.clone(), format!("hpom.{name}")))
            .collect();
        let mut names = shared.clone();
        for (name, def) in &defs {
            let mut as_shared = def.clone();
            rewrite_refs(&mut as_shared, &shared);
            if components
                .get(&format!("hpom.{name}"))
                .is_some_and(|existing| *existing != as_shared)
            {
                names.insert(name.clone(), format!("{root_name}.{name}"));
            }
        }
        for (name, mut def) in defs {
            rewrite_refs(&mut def, &names);
            if let Some(component) = names.get(&name) {
                components.insert(component.clone(), def);
            }
        }
        rewrite_refs(&mut root, &names);
        components.insert(root_name.to_string(), root);
    }
    if let Some(schemas) = doc
        .pointer_mut("/components/schemas")
        .and_then(Value::as_object_mut)
    {
        schemas.extend(components);
    }
    for (_, _, op) in operations_mut(doc) {
        if op.get("operationId").and_then(Value::as_str) == Some("create_library")
            && let Some(schema) = op
                .get_mut("requestBody")
                .and_then(|b| b.pointer_mut("/content/application~1json/schema"))
        {
            *schema = json!({"$ref": format!("#/components/schemas/{LIBRARY}")});
        }
    }
}
