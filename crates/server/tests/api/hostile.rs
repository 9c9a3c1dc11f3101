//! Documents a hostile client sends: each is refused with a problem naming the limit it is
//! over, and the server still answers afterwards (issue 12, part 3: one request must never
//! bring the server down).

use crate::helpers::*;
use reqwest::StatusCode;
use serde_json::{Value, json};

/// `1 + 1 + ... + 1`, `n` terms.
fn chain(n: usize, sep: &str) -> String {
    let mut s = String::from("1");
    for _ in 1..n {
        s.push_str(sep);
        s.push('1');
    }
    s
}

/// The CE-4 library with its first instruction's duration set to `expr`.
fn library_with(expr: &str) -> Value {
    let mut doc = ce4_library("hostile");
    doc["instructions"][0]["duration"] = json!(expr);
    doc
}

async fn assert_alive(app: &TestApp) {
    let r = app.get("/healthz").await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    // And it still does real work.
    create_library(app, "after-the-attack", "1").await;
}

#[tokio::test]
async fn an_800_kb_flat_expression_is_refused_and_the_server_still_answers() {
    let app = spawn_app().await;
    let doc = library_with(&chain(200_000, " + "));
    let size = doc.to_string().len();
    assert!((790_000..1_000_000).contains(&size), "{size} bytes");
    let r = app.post("/api/v1/libraries", &doc).await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_library");
    let err = &r.body["details"]["errors"][0];
    assert_eq!(err["path"], "/instructions/0/duration", "{}", r.text);
    let message = err["message"].as_str().unwrap();
    assert!(
        message.contains("over the limit max_expression_bytes = 16384"),
        "{message}"
    );
    assert!(r.text.len() < 2000, "the reply does not echo the document");
    // Under the byte limit but over the terms limit.
    let r = app
        .post("/api/v1/libraries", &library_with(&chain(8000, "+")))
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_library");
    assert!(
        r.text
            .contains("over the limit max_expression_terms = 4096"),
        "{}",
        r.text
    );
    assert_alive(&app).await;
    app.stop().await;
}

#[tokio::test]
async fn deep_nesting_and_exponential_sequences_are_refused_and_the_server_still_answers() {
    let app = spawn_app().await;
    let deep = "(".repeat(5000) + "1" + &")".repeat(5000);
    let r = app.post("/api/v1/libraries", &library_with(&deep)).await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_library");
    assert!(r.text.contains("max_expression_depth = 64"), "{}", r.text);
    // JSON nested 100,000 deep: serde_json's recursion limit.
    let text = library_with("DEEP")
        .to_string()
        .replace("\"DEEP\"", &("[".repeat(100_000) + &"]".repeat(100_000)));
    let r = app
        .post_raw("/api/v1/libraries", "application/json", text.into_bytes())
        .await;
    assert!(r.status.is_client_error(), "{} {}", r.status, r.text);
    // Sequences using the next one twice, 50 deep: 2^50 items if expanded.
    let mut doc = ce4_library("doubling");
    let instruction = doc["instructions"][0]["name"].clone();
    let seqs = doc["sequences"].as_array_mut().unwrap();
    for i in 0..50 {
        let items: Vec<Value> = if i < 49 {
            vec![json!({"sequence": format!("s{}", i + 1)}); 2]
        } else {
            vec![json!({"instruction": instruction})]
        };
        seqs.push(json!({"name": format!("s{i}"), "items": items}));
    }
    let r = app.post("/api/v1/libraries", &doc).await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_library");
    assert!(
        r.text.contains("max_expanded_items = 1000000"),
        "{}",
        r.text
    );
    assert_alive(&app).await;
    app.stop().await;
}
