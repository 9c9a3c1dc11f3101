//! Clients nobody here wrote: mainstream generators take the whole OpenAPI document served by
//! a real server (on `127.0.0.1`, an OS-chosen port), and what they generate works.
//!
//! - openapi-python-client (PyPI) generates a Python client from the served
//!   `/api/v1/openapi.json` with `tests/client/openapi-python-client.yaml`, without one
//!   warning and with a function for every operation; then `tests/client/ce4_walk.py` walks
//!   the CE-4 session with that client alone (library, job, session, the operator's actions
//!   to acceptance, the accepted commands).
//! - openapi-typescript (npm, in `tests/console`) generates TypeScript types from the served
//!   document, and `tsc --strict` checks them with `tests/client/ce4.ts`, which builds the
//!   walk's requests from those types and states what they refuse.
//!
//! `HPOM_OPENAPI_PYTHON_CLIENT` is the path of the `openapi-python-client` program; the walk
//! runs with the `python` beside it (the generated client needs httpx and attrs, which the
//! generator needs too). `.ci/run` installs a pinned version into `target/ci-venv`, and
//! `npm ci --prefix tests/console` the pinned openapi-typescript and typescript. Without
//! them a test is skipped with a line on stderr, unless `HPOM_REQUIRE_CLIENT_GENERATORS=1`:
//! then it fails. What is generated goes to `generated-client/` in the target's temp folder.
//!
//! Design: docs/design/openapi-for-generators.md

use crate::helpers::*;
use reqwest::StatusCode;
use serde_json::{Value, json};
use server::config::{ApiKeys, Role};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const ADMIN: &str = "admin-key-generated-client-0123456789";

/// How long one generator, compiler or the walk may run before it is killed.
const LIMIT: Duration = Duration::from_secs(300);

/// Whether a missing tool is a failure (`HPOM_REQUIRE_CLIENT_GENERATORS=1`), not a skip.
fn required() -> bool {
    std::env::var("HPOM_REQUIRE_CLIENT_GENERATORS").is_ok_and(|v| v == "1")
}

/// `Ok` when nothing is missing; else skips (`Err`, with a line on stderr) or, when the
/// tools are required, fails.
fn check_tools(test: &str, missing: &[String]) -> Result<(), ()> {
    if missing.is_empty() {
        return Ok(());
    }
    let what = missing.join("; ");
    assert!(
        !required(),
        "HPOM_REQUIRE_CLIENT_GENERATORS=1, but {test} lacks: {what}"
    );
    eprintln!("skipped: {test} needs {what}");
    Err(())
}

/// A fresh folder for what a generator writes: `generated-client/NAME` in the target's
/// temp folder.
fn output_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("generated-client")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `cmd` with stdout and stderr to one log, killing it after [`LIMIT`]; returns whether
/// it succeeded, its stdout and the log of both.
async fn run(mut cmd: Command) -> (bool, String, String) {
    tokio::task::spawn_blocking(move || {
        let out = tempfile::NamedTempFile::new().unwrap();
        let log = tempfile::NamedTempFile::new().unwrap();
        let mut child = cmd
            .stdin(Stdio::null())
            .stdout(out.reopen().unwrap())
            .stderr(log.reopen().unwrap())
            .spawn()
            .unwrap_or_else(|e| panic!("{cmd:?} does not start: {e}"));
        let ended = finished_within(&mut child, LIMIT);
        let passed = ended == Some(true);
        let stdout = std::fs::read_to_string(out.path()).unwrap_or_default();
        let mut stderr = std::fs::read_to_string(log.path()).unwrap_or_default();
        if ended.is_none() {
            stderr.push_str(&format!("\nkilled after {LIMIT:?}\n"));
        }
        (passed, stdout, stderr)
    })
    .await
    .unwrap()
}

/// The number of operations of the served document.
async fn operations(app: &TestApp) -> usize {
    let doc = app.get("/api/v1/openapi.json").await.body;
    doc["paths"]
        .as_object()
        .unwrap()
        .values()
        .map(|item| item.as_object().unwrap().len())
        .sum()
}

/// The Python modules under `dir` but `__init__.py` (the generated client has one module per
/// operation under `api/`).
fn modules(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(modules(&path));
        } else if path.extension().is_some_and(|e| e == "py")
            && path.file_name().is_some_and(|n| n != "__init__.py")
        {
            out.push(path);
        }
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_generated_python_client_walks_the_ce4_session() {
    let generator = std::env::var_os("HPOM_OPENAPI_PYTHON_CLIENT").map(PathBuf::from);
    let python = generator.as_ref().map(|g| g.with_file_name("python"));
    let mut missing = Vec::new();
    match (&generator, &python) {
        (Some(g), Some(p)) if g.is_file() && p.is_file() => {}
        (Some(g), _) => missing.push(format!(
            "the openapi-python-client program and a python beside it (HPOM_OPENAPI_PYTHON_CLIENT={})",
            g.display()
        )),
        _ => missing.push("HPOM_OPENAPI_PYTHON_CLIENT (the openapi-python-client program)".into()),
    }
    let (Ok(()), Some(generator), Some(python)) = (
        check_tools("the generated Python client test", &missing),
        generator,
        python,
    ) else {
        return;
    };
    let server = spawn_with(|c| c.keys = ApiKeys::none().with(ADMIN, Role::Admin)).await;
    let app = server.with_key(Some(ADMIN));
    let dir = output_dir("python");
    let package = dir.join("hpom_client");

    let start = Instant::now();
    let mut cmd = Command::new(&generator);
    cmd.arg("generate")
        .arg("--url")
        .arg(format!("{}/api/v1/openapi.json", server.base))
        .arg("--config")
        .arg(root().join("tests/client/openapi-python-client.yaml"))
        .args(["--meta", "none", "--fail-on-warning", "--overwrite"])
        .arg("--output-path")
        .arg(&package)
        .current_dir(&dir);
    let (passed, stdout, stderr) = run(cmd).await;
    eprintln!(
        "openapi-python-client took {:.1} s:\n{stdout}{stderr}",
        start.elapsed().as_secs_f64()
    );
    assert!(passed, "openapi-python-client failed:\n{stdout}\n{stderr}");
    let all = format!("{stdout}{stderr}");
    assert!(!all.contains("Warning"), "it dropped something:\n{all}");
    let expected = operations(&app).await;
    let generated = modules(&package.join("api")).len();
    assert_eq!(generated, expected, "operations generated of those served");

    let start = Instant::now();
    let mut cmd = Command::new(&python);
    cmd.arg(root().join("tests/client/ce4_walk.py"))
        .arg(&server.base)
        .arg(ADMIN)
        .env("PYTHONPATH", &dir)
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .current_dir(&dir);
    let (passed, stdout, stderr) = run(cmd).await;
    eprintln!(
        "tests/client/ce4_walk.py took {:.1} s:\n{stderr}",
        start.elapsed().as_secs_f64()
    );
    assert!(passed, "the walk failed:\n{stdout}\n{stderr}");
    // The session id is the last line, and that session was accepted with the edit of stage 2.
    let id = stdout.lines().last().unwrap_or_default();
    let s = app.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(s.status, StatusCode::OK, "{}", s.text);
    assert_eq!(s.body["stage"], "accepted", "{}", s.text);
    for line in ["trial_shots = 1", "consistent=true"] {
        assert!(stderr.contains(line), "{line} missing:\n{stderr}");
    }
    // What the client read of the accepted commands is what the server has.
    let commands = app
        .get(&format!("/api/v1/sessions/{id}/commands"))
        .await
        .body;
    let read = format!(
        "commands: {}, sha256 {}",
        commands["commands"].as_array().unwrap().len(),
        commands["sha256"].as_str().unwrap()
    );
    assert!(stderr.contains(&read), "{read} missing:\n{stderr}");
    server.stop().await;
}

#[tokio::test]
async fn openapi_typescript_output_type_checks() {
    let bin = root().join("tests/console/node_modules/.bin");
    let mut missing = Vec::new();
    let node = Command::new("node")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !node {
        missing.push("node on PATH".to_string());
    }
    for tool in ["openapi-typescript", "tsc"] {
        if !bin.join(tool).is_file() {
            missing.push(format!(
                "{} (npm ci --prefix tests/console)",
                bin.join(tool).display()
            ));
        }
    }
    if check_tools("the openapi-typescript test", &missing).is_err() {
        return;
    }
    let app = spawn_app().await;
    let dir = output_dir("typescript");
    let types = dir.join("hpom-api.d.ts");

    let start = Instant::now();
    let mut cmd = Command::new(bin.join("openapi-typescript"));
    // A default is what the server takes for a field left out, so the field is optional (a
    // request need not send it); openapi-typescript's own default makes it required.
    cmd.arg(format!("{}/api/v1/openapi.json", app.base))
        .args(["--default-non-nullable", "false"])
        .arg("--output")
        .arg(&types)
        .current_dir(&dir);
    let (passed, stdout, stderr) = run(cmd).await;
    eprintln!(
        "openapi-typescript took {:.1} s:\n{stdout}{stderr}",
        start.elapsed().as_secs_f64()
    );
    assert!(passed, "openapi-typescript failed:\n{stdout}\n{stderr}");
    let generated = std::fs::read_to_string(&types).unwrap();
    assert!(generated.contains("ActionChooseOption"), "{generated}");

    // tests/client/ce4.ts imports the types as `hpom-api`.
    let config = json!({
        "compilerOptions": {
            "strict": true,
            "noEmit": true,
            "target": "es2022",
            "lib": ["es2022"],
            "module": "esnext",
            "moduleResolution": "bundler",
            "types": [],
            "paths": {"hpom-api": [types]},
        },
        "files": [root().join("tests/client/ce4.ts")],
    });
    let tsconfig = dir.join("tsconfig.json");
    std::fs::write(&tsconfig, config.to_string()).unwrap();
    let start = Instant::now();
    let mut cmd = Command::new(bin.join("tsc"));
    cmd.arg("-p").arg(&tsconfig).current_dir(&dir);
    let (passed, stdout, stderr) = run(cmd).await;
    eprintln!(
        "tsc took {:.1} s:\n{stdout}{stderr}",
        start.elapsed().as_secs_f64()
    );
    assert!(
        passed,
        "the generated types do not check:\n{stdout}\n{stderr}"
    );
    app.stop().await;
}

/// The components a schema refers to through union branches and array items, not through
/// an object's properties or a `not` (the edges a generator cannot type a recursion along).
fn union_refs<'a>(v: &'a Value, out: &mut Vec<&'a str>) {
    match v {
        Value::Object(m) => {
            if let Some(r) = m.get("$ref").and_then(Value::as_str) {
                out.extend(r.strip_prefix("#/components/schemas/"));
            }
            for (key, x) in m {
                if !matches!(key.as_str(), "properties" | "additionalProperties" | "not") {
                    union_refs(x, out);
                }
            }
        }
        Value::Array(a) => a.iter().for_each(|x| union_refs(x, out)),
        _ => {}
    }
}

/// A component that reaches itself along [`union_refs`] edges: the cycle, if there is one.
fn union_cycle(schemas: &serde_json::Map<String, Value>) -> Option<Vec<String>> {
    fn visit(
        name: &str,
        schemas: &serde_json::Map<String, Value>,
        path: &mut Vec<String>,
        done: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        if let Some(at) = path.iter().position(|p| p == name) {
            return Some(path[at..].to_vec());
        }
        if done.iter().any(|d| d == name) {
            return None;
        }
        path.push(name.to_string());
        let mut next = Vec::new();
        union_refs(&schemas[name], &mut next);
        for n in next.into_iter().filter(|n| schemas.contains_key(*n)) {
            if let Some(cycle) = visit(n, schemas, path, done) {
                return Some(cycle);
            }
        }
        path.pop();
        done.push(name.to_string());
        None
    }
    let mut done = Vec::new();
    schemas
        .keys()
        .find_map(|name| visit(name, schemas, &mut Vec::new(), &mut done))
}

/// Every `oneOf` and `anyOf` under `v`, with where it is.
fn unions<'a>(v: &'a Value, at: String, out: &mut Vec<(String, &'a Vec<Value>)>) {
    match v {
        Value::Object(m) => {
            for (key, x) in m {
                if let ("oneOf" | "anyOf", Value::Array(branches)) = (key.as_str(), x) {
                    out.push((at.clone(), branches));
                }
                unions(x, format!("{at}/{key}"), out);
            }
        }
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| unions(x, format!("{at}/{i}"), out)),
        _ => {}
    }
}

#[test]
fn the_document_has_none_of_the_forms_generators_drop() {
    let doc = server::openapi::document(&server::Config::new("x.db"));
    let schemas = doc["components"]["schemas"].as_object().unwrap();
    // No recursion but through a model's properties (hpom.Value's list is under `not`).
    assert_eq!(union_cycle(schemas), None);
    let mut all = Vec::new();
    unions(&doc, String::new(), &mut all);
    assert!(all.len() > 10, "{} unions", all.len());
    for (at, branches) in all {
        // Object variants are components (a generator names them), and a union is not a list
        // of string constants (an enum is).
        for b in branches {
            assert!(b["properties"].is_null(), "{at}: an inline object variant");
        }
        assert!(
            !branches.iter().all(|b| b["const"].is_string()),
            "{at}: a union of string constants"
        );
    }
    // The operator's action: a variant per tag, each named, and a discriminator.
    let action = &schemas["Action"];
    let mapping = action["discriminator"]["mapping"].as_object().unwrap();
    let variants = action["oneOf"].as_array().unwrap();
    assert_eq!(mapping.len(), variants.len());
    assert_eq!(action["discriminator"]["propertyName"], "type");
    for (tag, target) in mapping {
        assert!(variants.iter().any(|v| v["$ref"] == *target), "{tag}");
        let name = target.as_str().unwrap().rsplit('/').next().unwrap();
        assert_eq!(schemas[name]["properties"]["type"]["enum"], json!([tag]));
    }
    assert!(mapping.contains_key("choose_option") && mapping.contains_key("accept"));
}

/// Whether `instance` is valid against the component `name` of `doc`.
fn valid(doc: &Value, name: &str, instance: &Value) -> bool {
    let schema = json!({
        "$ref": format!("#/components/schemas/{name}"),
        "components": doc["components"],
    });
    jsonschema::validator_for(&schema)
        .unwrap()
        .is_valid(instance)
}

#[test]
fn the_shaped_schemas_allow_and_refuse_what_the_server_does() {
    let doc = server::openapi::document(&server::Config::new("x.db"));
    let values = [
        json!(true),
        json!(3),
        json!(2.5),
        json!("S2"),
        json!({"x": 1.0, "y": -2.0}),
        json!([{"x": 1.0, "y": 2.0}, {"x": 3.0, "y": 4.0}]),
        json!([1, [2, [3, ["deep", {"x": 0.0, "y": 0.0}]]]]),
        json!([]),
        json!(null),
        json!([null]),
        json!([1, [2, [null]]]),
        json!({"x": 1.0}),
        json!([[{"x": 1.0, "y": 2.0, "z": 3.0}]]),
        json!({"a": 1}),
    ];
    for v in &values {
        let server = serde_json::from_value::<hpom::value::Value>(v.clone()).is_ok();
        assert_eq!(valid(&doc, "hpom.Value", v), server, "hpom.Value {v}");
    }
    let actions = [
        json!({"type": "proceed"}),
        json!({"type": "choose_option", "operation": 0, "option": "quick"}),
        json!({"type": "set_branch", "behavior": "b02", "name": "trial_shots", "value": 1}),
        json!({"type": "set_parameter", "operation": 1, "name": "to", "value": [[{"x": 1.0, "y": 2.0}]]}),
        json!({"type": "set_parameter", "operation": 1, "name": "to", "value": [[null]]}),
        json!({"type": "revise", "to": "coarse_behaviors"}),
        json!({"type": "revise", "to": "accepted"}),
        json!({"type": "choose_option", "operation": 0}),
        json!({"type": "launch"}),
        json!({"type": "accept"}),
    ];
    for a in &actions {
        // The action's `value` is read as JSON, then as an HPOM value (422 if it is not).
        let server = serde_json::from_value::<server::api::sessions::Action>(a.clone()).is_ok()
            && a.get("value")
                .is_none_or(|v| serde_json::from_value::<hpom::value::Value>(v.clone()).is_ok());
        assert_eq!(valid(&doc, "Action", a), server, "Action {a}");
    }
    for t in ["int", "position", "path", "pointer", ""] {
        let server = serde_json::from_value::<hpom::value::ParamType>(json!(t)).is_ok();
        assert_eq!(valid(&doc, "hpom.ParamType", &json!(t)), server, "{t}");
    }
}
