//! Server-sent events of planning runs, with Last-Event-ID resume.

use crate::helpers::*;
use reqwest::StatusCode;
use serde_json::json;
use std::time::Duration;

#[tokio::test]
async fn a_finished_run_replays_its_events_and_resumes_after_an_id() {
    let app = spawn_app().await;
    let id = app
        .submit(&rover_domain(), &rover_problem("p01"), json!({}))
        .await;
    app.wait_finished(&id, Duration::from_secs(30)).await;
    let url = format!("{}/api/v1/plan/{id}/events", app.base);
    let r = app.client.get(&url).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(r.headers()["content-type"], "text/event-stream");
    // The stream ends by itself after the final status.
    let events = read_events(r, Duration::from_secs(10), |_| false).await;
    let ids: Vec<i64> = events.iter().map(|e| e.0).collect();
    assert_eq!(ids, (1..=events.len() as i64).collect::<Vec<_>>());
    assert_eq!(
        (events[0].1.as_str(), &events[0].2),
        ("status", &json!({"status": "queued"}))
    );
    assert_eq!(events[1].2["status"], "running");
    assert!(
        events
            .iter()
            .any(|e| e.1 == "plan_found" && e.2["value"] == 86.001)
    );
    let last = events.last().unwrap();
    assert_eq!(
        (last.1.as_str(), &last.2["status"]),
        ("status", &json!("solved"))
    );
    // Resume after the second event: only the later ones come.
    let r = app
        .client
        .get(&url)
        .header("last-event-id", "2")
        .send()
        .await
        .unwrap();
    let rest = read_events(r, Duration::from_secs(10), |_| false).await;
    assert_eq!(rest, events[2..].to_vec());
    // The query parameter does the same for clients that cannot set headers.
    let r = app
        .client
        .get(format!("{url}?after=3"))
        .send()
        .await
        .unwrap();
    assert_eq!(
        read_events(r, Duration::from_secs(10), |_| false).await,
        events[3..].to_vec()
    );
    // After the last one: an empty stream that ends.
    let r = app
        .client
        .get(&url)
        .header("last-event-id", last.0.to_string())
        .send()
        .await
        .unwrap();
    assert!(
        read_events(r, Duration::from_secs(10), |_| false)
            .await
            .is_empty()
    );
    // Not an event number (an empty one included, which the document's integer has no
    // form for), and a negative `after`: 400.
    for bad in ["soon", "", "-1"] {
        let r = reply(
            app.client
                .get(&url)
                .header("last-event-id", bad)
                .send()
                .await
                .unwrap(),
        )
        .await;
        assert_problem(&r, StatusCode::BAD_REQUEST, "invalid_last_event_id");
    }
    let r = reply(
        app.client
            .get(format!("{url}?after=-1"))
            .send()
            .await
            .unwrap(),
    )
    .await;
    assert_problem(&r, StatusCode::BAD_REQUEST, "invalid_query");
    app.stop().await;
}

#[tokio::test]
async fn a_live_stream_follows_progress_and_cancellation() {
    let app = spawn_app().await;
    let (domain, problem) = holes();
    let id = app
        .submit(&domain, &problem, json!({"timeout_seconds": 120}))
        .await;
    let url = format!("{}/api/v1/plan/{id}/events", app.base);
    let r = app.client.get(&url).send().await.unwrap();
    let first = read_events(r, Duration::from_secs(30), |e| e.1 == "progress").await;
    assert!(
        first.iter().any(|e| e.2["status"] == "running"),
        "{first:?}"
    );
    let progress = &first.last().unwrap().2;
    assert!(progress["expanded"].as_u64().is_some(), "{progress}");
    assert!(progress["elapsed_seconds"].as_f64().is_some());
    // Disconnect, cancel, and reconnect where we left off: nothing lost, nothing repeated.
    let seen = first.last().unwrap().0;
    assert_eq!(
        app.delete(&format!("/api/v1/plan/{id}")).await.status,
        StatusCode::ACCEPTED
    );
    let r = app
        .client
        .get(&url)
        .header("last-event-id", seen.to_string())
        .send()
        .await
        .unwrap();
    let rest = read_events(r, Duration::from_secs(30), |_| false).await;
    assert_eq!(rest.first().map(|e| e.0), Some(seen + 1), "{rest:?}");
    assert!(rest.iter().any(|e| e.1 == "cancel_requested"));
    let last = rest.last().unwrap();
    assert_eq!(last.2["status"], "cancelled", "{rest:?}");
    app.stop().await;
}
