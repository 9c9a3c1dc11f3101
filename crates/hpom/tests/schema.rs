//! The library's JSON Schema: the checked-in copy is current, and the CE-4 library validates
//! against it. `HPOM_UPDATE_SCHEMA=1 cargo test -p hpom --test schema` rewrites the copy.

#![allow(clippy::unwrap_used)]

use std::path::Path;

fn root() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn generated() -> String {
    serde_json::to_string_pretty(&hpom::library_schema()).unwrap() + "\n"
}

#[test]
fn checked_in_schema_is_current() {
    let path = root().join("api/hpom-library.schema.json");
    if std::env::var_os("HPOM_UPDATE_SCHEMA").is_some() {
        std::fs::write(&path, generated()).unwrap();
    }
    let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        on_disk == generated(),
        "api/hpom-library.schema.json is stale: run HPOM_UPDATE_SCHEMA=1 cargo test -p hpom --test schema"
    );
}

#[test]
fn ce4_library_validates_against_the_schema() {
    let schema = hpom::library_schema();
    let validator = jsonschema::validator_for(&schema).unwrap();
    let text =
        std::fs::read_to_string(root().join("tests/scenarios/ce4-yutu2/library.json")).unwrap();
    let lib: serde_json::Value = serde_json::from_str(&text).unwrap();
    let errors: Vec<String> = validator
        .iter_errors(&lib)
        .map(|e| format!("{} at {}", e, e.instance_path()))
        .collect();
    assert!(errors.is_empty(), "{errors:#?}");
    // And the schema rejects what the types reject.
    let mut bad = lib.clone();
    bad["behaviors"][0]["insertable"] = serde_json::json!("maybe");
    assert!(!validator.is_valid(&bad));
    bad = lib;
    bad["instructions"][0]["kind"] = serde_json::json!("teleport");
    assert!(!validator.is_valid(&bad));
}
