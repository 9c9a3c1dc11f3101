//! Opening the database: WAL, foreign keys, checkpoints, kept read connections, locations.

use super::*;

#[tokio::test]
async fn opens_with_wal_and_foreign_keys_and_reopens() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.db");
    let store = Store::open(&path).await.unwrap();
    let mode: String = sqlx::query_scalar("PRAGMA journal_mode")
        .fetch_one(&store.pool)
        .await
        .unwrap();
    assert_eq!(mode, "wal");
    for (pragma, value) in [("foreign_keys", 1), ("wal_autocheckpoint", 0)] {
        let v: i64 = sqlx::query_scalar(sqlx::AssertSqlSafe(format!("PRAGMA {pragma}")))
            .fetch_one(&store.writer)
            .await
            .unwrap();
        assert_eq!(v, value, "{pragma}");
    }
    let lib = library(&store, "a", "1").await;
    store.close().await;
    // Migrations are idempotent and data survives.
    let again = Store::open(&path).await.unwrap();
    assert_eq!(again.get_library(lib.id).await.unwrap(), lib);
    again.ping().await.unwrap();
}

/// With SQLite's automatic checkpoints off (above), the store's own keep the log bounded under
/// writes that never pause, and restart it (a checkpoint alone, beside the writes, never let
/// the log start again: it grew with everything written).
#[tokio::test]
pub(super) async fn the_log_is_checkpointed_and_restarted_while_writes_go_on() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.db");
    let store = Store::open(&path).await.unwrap();
    let run = store.create_run(new_run()).await.unwrap();
    let pad = "x".repeat(64 * 1024);
    let log = path.with_extension("db-wal");
    let (mut written, mut largest) = (0, 0);
    for i in 0..250 {
        store
            .append_event(
                EventStream::Run(run.id),
                NewEvent::new(EventKind::Progress, json!({"i": i, "pad": pad})),
            )
            .await
            .unwrap();
        written += pad.len() as u64;
        largest = largest.max(std::fs::metadata(&log).map_or(0, |m| m.len()));
        tokio::time::sleep(Duration::from_millis(8)).await;
    }
    assert!(
        largest < written / 2,
        "the log reached {largest} bytes for {written} written"
    );
}

/// Reads of a session's row keep their connections out of the pool between reads
/// (`stash`): they go on answering, an unknown session included, and closing the store is not
/// held up by them.
#[tokio::test]
async fn kept_read_connections_answer_and_let_the_store_close() {
    let (_d, store) = fresh().await;
    kept_reads_on(store).await;
}

pub(super) async fn kept_reads_on(store: Store) {
    let j = job(&store).await;
    let (s, _) = store
        .create_session(NewSession {
            iterand: None,
            summary: json!({"n": 1}),
            ..new_session(&j)
        })
        .await
        .unwrap();
    // Concurrent reads, so that several connections are kept.
    let reads: Vec<_> = (0..20)
        .map(|_| {
            let store = store.clone();
            tokio::spawn(async move { store.get_session_summary(s.id).await })
        })
        .collect();
    for r in reads {
        assert_eq!(r.await.unwrap().unwrap().id, s.id);
    }
    assert!(matches!(
        store.get_session_summary(SessionId::new()).await,
        Err(StoreError::NotFound { .. })
    ));
    assert_eq!(store.get_session_summary(s.id).await.unwrap().revision, 0);
    tokio::time::timeout(Duration::from_secs(10), store.close())
        .await
        .expect("the store closes with read connections kept");
}

/// With one read connection nothing is kept (it would be the pool's last), so the other reads
/// still get it.
#[tokio::test]
async fn a_pool_of_one_keeps_no_read_connection() {
    let dir = tempfile::tempdir().unwrap();
    let location = Location::Sqlite(dir.path().join("t.db"));
    let pools = Pools {
        connections: Some(1),
        writers: None,
    };
    let store = Store::connect_with(&location, pools).await.unwrap();
    let j = job(&store).await;
    let (s, _) = store.create_session(new_session(&j)).await.unwrap();
    store.get_session_summary(s.id).await.unwrap();
    let listed = tokio::time::timeout(
        Duration::from_secs(10),
        store.list_sessions(j.id, page(10, None)),
    )
    .await
    .expect("the pool's one connection is free");
    assert_eq!(listed.unwrap().items.len(), 1);
}

#[test]
fn locations_parse_and_hide_passwords() {
    let pg: Location = "postgres://hpom:s3cret@db:5432/hpom".parse().unwrap();
    assert_eq!(pg.backend(), Backend::Postgres);
    assert_eq!(pg.to_string(), "postgres://hpom:***@db:5432/hpom");
    assert_eq!(pg.to_arg(), "postgres://hpom:s3cret@db:5432/hpom");
    let no_password: Location = "postgresql://hpom@db/hpom".parse().unwrap();
    assert_eq!(no_password.to_string(), "postgresql://hpom@db/hpom");
    for (text, path) in [
        ("./hpom.db", "./hpom.db"),
        ("sqlite:///tmp/x.db", "/tmp/x.db"),
        ("sqlite:x.db", "x.db"),
    ] {
        let l: Location = text.parse().unwrap();
        assert_eq!(l, Location::Sqlite(path.into()), "{text}");
    }
}
