//! Hostile documents: every one is refused with the limit it is over, named, at the JSON
//! pointer of what is too big; none brings the process down (issue 12, part 3).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use hpom::{Issues, Limits, Registry};
use serde_json::{Value, json};

const CE4: &str = include_str!("../../../tests/scenarios/ce4-yutu2/library.json");

fn ce4() -> Value {
    serde_json::from_str(CE4).expect("CE-4 library JSON")
}

/// `1 + 1 + ... + 1`, `n` terms.
fn chain(n: usize) -> String {
    let mut s = String::with_capacity(4 * n);
    s.push('1');
    for _ in 1..n {
        s.push_str(" + 1");
    }
    s
}

/// Reads and checks a library document.
fn load(doc: &Value, limits: &Limits) -> Result<hpom::Compiled, Issues> {
    let lib = hpom::parse_library_with(&doc.to_string(), limits)?;
    hpom::check_library_with(&lib, &Registry::builtin(), limits)
}

fn fault(r: Result<hpom::Compiled, Issues>) -> (String, String) {
    match r {
        Ok(_) => panic!("expected a fault"),
        Err(i) => {
            assert!(!i.0.is_empty());
            (i.0[0].pointer.clone(), i.0[0].message.clone())
        }
    }
}

/// The CE-4 library with its first instruction's duration replaced by `expr`.
fn with_duration(expr: &str) -> Value {
    let mut doc = ce4();
    doc["instructions"][0]["duration"] = json!(expr);
    doc
}

#[test]
fn the_ce4_library_passes_untouched() {
    assert!(load(&ce4(), &Limits::DEFAULT).is_ok());
    assert!(hpom::check_library(&hpom::parse_library(CE4).unwrap(), &Registry::builtin()).is_ok());
}

#[test]
fn a_200000_term_expression_is_refused_by_name_at_its_pointer() {
    let doc = with_duration(&chain(200_000));
    assert!(doc.to_string().len() > 790_000);
    let (pointer, message) = fault(load(&doc, &Limits::DEFAULT));
    assert_eq!(pointer, "/instructions/0/duration");
    assert!(
        message.contains("over the limit max_expression_bytes = 16384"),
        "{message}"
    );
    assert!(
        message.len() < 400,
        "the message quotes only the start: {message}"
    );
    // With room for the bytes, the terms limit refuses it.
    let mut roomy = Limits::DEFAULT;
    roomy.expression.max_bytes = 1 << 20;
    let (_, message) = fault(load(&doc, &roomy));
    assert!(
        message.contains("over the limit max_expression_terms = 4096"),
        "{message}"
    );
}

#[test]
fn a_deep_parenthesised_nest_is_refused() {
    let deep = "(".repeat(100_000) + "1" + &")".repeat(100_000);
    let (_, message) = fault(load(&with_duration(&deep), &Limits::DEFAULT));
    assert!(message.contains("max_expression_bytes"), "{message}");
    let mut roomy = Limits::DEFAULT;
    roomy.expression.max_bytes = 1 << 20;
    let (pointer, message) = fault(load(&with_duration(&deep), &roomy));
    assert_eq!(pointer, "/instructions/0/duration");
    assert!(
        message.contains("over the limit max_expression_depth = 64"),
        "{message}"
    );
}

#[test]
fn deep_json_is_refused_by_serde_json_recursion_limit() {
    let deep = "[".repeat(100_000) + &"]".repeat(100_000);
    // Where any JSON value is admitted: an untagged value source, a `const`, a default.
    let mut doc = ce4();
    doc["instructions"][0]["duration"] = json!("DEEP");
    doc["operations"][0]["params"][0]["default"] = json!("DEEP");
    let text = doc.to_string().replace("\"DEEP\"", &deep);
    let err = hpom::parse_library(&text).unwrap_err();
    assert!(err.to_string().contains("recursion limit"), "{err}");
    let sc = include_str!("../../../tests/scenarios/ce4-yutu2/scenario.json");
    let mut sc: Value = serde_json::from_str(sc).unwrap();
    sc["operations"][0]["params"] = json!({"site": "DEEP"});
    let text = sc.to_string().replace("\"DEEP\"", &deep);
    let err = hpom::parse_scenario(&text).unwrap_err();
    assert!(err.to_string().contains("recursion limit"), "{err}");
}

#[test]
fn counts_per_document_are_bounded() {
    let limits = Limits {
        max_instructions: 10,
        max_behaviors: 5,
        ..Limits::DEFAULT
    };
    let err = hpom::parse_library_with(CE4, &limits).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("/instructions: 15 instructions, over the limit max_instructions = 10"),
        "{text}"
    );
    assert!(
        text.contains("/behaviors: 7 behaviors, over the limit max_behaviors = 5"),
        "{text}"
    );
    let items = Limits {
        max_sequence_items: 3,
        ..Limits::DEFAULT
    };
    let err = hpom::parse_library_with(CE4, &items).unwrap_err();
    assert!(err.to_string().contains("max_sequence_items = 3"), "{err}");
    let sc = include_str!("../../../tests/scenarios/ce4-yutu2/scenario.json");
    let one = Limits {
        max_scenario_operations: 0,
        ..Limits::DEFAULT
    };
    let err = hpom::parse_scenario_with(sc, &one).unwrap_err();
    assert!(
        err.to_string().contains("max_scenario_operations = 0"),
        "{err}"
    );
}

/// The CE-4 library plus sequences `s0 … s{n-1}`, each using the next `uses` times; the
/// first behavior's sequence starts the chain.
fn chained(n: usize, uses: usize) -> Value {
    let mut doc = ce4();
    let instruction = doc["instructions"][0]["name"].clone();
    let seqs = doc["sequences"].as_array_mut().unwrap();
    for i in 0..n {
        let items: Vec<Value> = if i + 1 < n {
            (0..uses)
                .map(|_| json!({"sequence": format!("s{}", i + 1)}))
                .collect()
        } else {
            vec![json!({"instruction": instruction})]
        };
        seqs.push(json!({"name": format!("s{i}"), "items": items}));
    }
    doc
}

#[test]
fn a_long_chain_of_sub_sequences_is_refused_by_depth() {
    let (_, message) = fault(load(&chained(5_000, 1), &Limits::DEFAULT));
    assert!(
        message.contains("over the limit max_sequence_depth = 64"),
        "{message}"
    );
}

#[test]
fn a_doubling_chain_of_sub_sequences_is_refused_by_the_expansion_budget() {
    let started = std::time::Instant::now();
    let (_, message) = fault(load(&chained(50, 2), &Limits::DEFAULT));
    assert!(
        message.contains("over the limit max_expanded_items = 1000000"),
        "{message}"
    );
    assert!(started.elapsed().as_secs() < 60, "bounded work");
}

#[test]
fn a_chain_within_the_limits_still_checks() {
    let mut doc = chained(30, 1);
    doc["behaviors"][0]["sequence"] = json!("s0");
    // The behavior's parameters may no longer be read; the check passes or names
    // something other than a limit.
    match load(&doc, &Limits::DEFAULT) {
        Ok(_) => {}
        Err(i) => assert!(!i.to_string().contains("over the limit"), "{i}"),
    }
}
