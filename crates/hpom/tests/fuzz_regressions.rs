//! Inputs the `documents` fuzz target (`crates/hpom/fuzz`) found or was seeded with, replayed
//! through its properties: no panic (nor stack overflow), and a parsed expression prints to a
//! text that reads back to the same expression.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use hpom::expr::{Expr, Scope};
use hpom::value::Value;
use std::path::Path;

struct Names;
impl Scope for Names {
    fn get(&self, name: &str) -> Option<Value> {
        match name.len() % 4 {
            0 => Some(Value::Float(name.len() as f64)),
            1 => Some(Value::Str(name.into())),
            2 => Some(Value::Bool(name.len().is_multiple_of(3))),
            _ => Some(Value::Int(i64::MIN)),
        }
    }
    fn call(&self, _name: &str, args: &[Value]) -> Option<Result<Value, String>> {
        Some(Ok(Value::Float(args.len() as f64)))
    }
}

fn properties(text: &str, ce4: &hpom::Compiled) {
    if let Ok(e) = Expr::parse(text) {
        let _ = e.eval(&Names);
        let _ = e.names();
        let printed = e.to_string();
        assert_eq!(Expr::parse(&printed).ok(), Some(e), "{printed}");
    }
    if let Ok(lib) = hpom::parse_library(text) {
        let _ = hpom::check_library(&lib, &hpom::Registry::builtin());
    }
    if let Ok(sc) = hpom::parse_scenario(text) {
        let _ = hpom::check_scenario(&sc, &ce4.library);
    }
}

#[test]
fn every_recorded_input_is_handled() {
    let text = include_str!("../../../tests/scenarios/ce4-yutu2/library.json");
    let ce4 = hpom::check_library(
        &hpom::parse_library(text).unwrap(),
        &hpom::Registry::builtin(),
    )
    .unwrap();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir)
        .expect("regression folder")
        .flatten()
    {
        let bytes = std::fs::read(entry.path()).expect("readable");
        properties(&String::from_utf8_lossy(&bytes), &ce4);
        n += 1;
    }
    assert!(n >= 2, "expected the recorded inputs in {}", dir.display());
}
