//! Libraries and jobs: immutable versions, pages, references, the schema's rules.

use super::*;

#[tokio::test]
async fn library_versions_are_immutable() {
    let (_d, store) = fresh().await;
    let new = NewLibrary {
        name: "ce4".into(),
        version: "1".into(),
        body: json!({"name": "ce4", "version": "1", "behaviors": [1, 2]}),
    };
    let first = store.create_library(new.clone()).await.unwrap();
    let Created::New(lib) = first else {
        panic!("expected a new row")
    };
    // The same content again is a no-op.
    assert_eq!(
        store.create_library(new.clone()).await.unwrap(),
        Created::Existing(lib.clone())
    );
    // Other content under the same version is refused.
    let mut other = new.clone();
    other.body = json!({"name": "ce4", "version": "1", "behaviors": []});
    match store.create_library(other).await {
        Err(StoreError::LibraryVersionExists { id, .. }) => assert_eq!(id, lib.id),
        r => panic!("expected a conflict, got {r:?}"),
    }
    // Even raw SQL cannot change a stored version.
    let r = sqlx::query("UPDATE libraries SET body = '{}' WHERE id = $1")
        .bind(lib.id.to_string())
        .execute(&store.pool)
        .await;
    assert!(r.is_err());
    assert_eq!(store.find_library("ce4", "1").await.unwrap(), lib);
    assert!(matches!(
        store.find_library("ce4", "2").await,
        Err(StoreError::NotFound { .. })
    ));
    assert!(matches!(
        store.get_library(LibraryId::new()).await,
        Err(StoreError::NotFound { .. })
    ));
}

#[tokio::test]
async fn lists_paginate_newest_first() {
    let (_d, store) = fresh().await;
    for v in 1..=5 {
        library(&store, "a", &v.to_string()).await;
    }
    library(&store, "b", "1").await;
    let p1 = store
        .list_libraries(Some("a"), page(2, None))
        .await
        .unwrap();
    let names: Vec<_> = p1.items.iter().map(|l| l.version.as_str()).collect();
    assert_eq!(names, ["5", "4"]);
    let p2 = store
        .list_libraries(Some("a"), page(2, p1.next))
        .await
        .unwrap();
    let p3 = store
        .list_libraries(Some("a"), page(2, p2.next))
        .await
        .unwrap();
    assert_eq!(p3.items.len(), 1);
    assert_eq!(p3.items[0].version, "1");
    assert_eq!(p3.next, None);
    let all = store.list_libraries(None, page(200, None)).await.unwrap();
    assert_eq!(all.items.len(), 6);
    assert_eq!(all.next, None);
}

#[tokio::test]
async fn jobs_need_their_library() {
    let (_d, store) = fresh().await;
    let r = store
        .create_job(NewJob {
            library: LibraryId::new(),
            name: None,
            scenario: json!({}),
            limits: json!({}),
        })
        .await;
    assert!(matches!(
        r,
        Err(StoreError::NotFound {
            what: "library",
            ..
        })
    ));
    let j = job(&store).await;
    assert_eq!(store.get_job(j.id).await.unwrap(), j);
    let list = store.list_jobs(page(10, None)).await.unwrap();
    assert_eq!(list.items.len(), 1);
    assert_eq!(list.items[0].id, j.id);
    assert!(matches!(
        store.get_job(JobId::new()).await,
        Err(StoreError::NotFound { what: "job", .. })
    ));
}

/// The schema's own rules hold whoever writes to the database, not only the store's methods.
#[tokio::test]
async fn the_schema_keeps_versions_immutable_and_references_whole() {
    let (_d, store) = fresh().await;
    schema_rules_on(store).await;
}

pub(super) async fn schema_rules_on(store: Store) {
    let pool = store.pool.clone();
    let lib = library(&store, "ce4", "1").await;
    // Library versions are immutable (a trigger), even to a direct UPDATE.
    let r = sqlx::query("UPDATE libraries SET body = '{}' WHERE id = $1")
        .bind(lib.id.to_string())
        .execute(&pool)
        .await;
    assert!(r.is_err(), "{r:?}");
    // A job must name a stored library.
    let r = sqlx::query(
        "INSERT INTO jobs (id, library_id, name, scenario, limits, created_at)
         VALUES ('j', 'no-such-library', 'x', '{}', '{}', 0)",
    )
    .execute(&pool)
    .await;
    assert!(r.is_err(), "foreign keys are on: {r:?}");
    // Whether session states must be JSON depends on the backend: see
    // `session_json_that_is_not_json_is_refused_or_reported`.
}
