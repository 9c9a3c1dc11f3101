//! Claiming automatic work when several servers share one database.
//!
//! Planning runs (`status = 'queued'`) and sessions in an automatic stage are taken with a
//! **lease**: an owner id and `lease_until` (unix ms), renewed while the work goes on
//! ([`Store::renew_run`], [`Store::renew_session`]); a lease past its time is free. A claim is
//! one transaction (`SELECT ... FOR UPDATE SKIP LOCKED` on PostgreSQL, `BEGIN IMMEDIATE` on
//! SQLite). A lease guards against doing the work twice at once; that a session never
//! advances twice from one revision is the compare-and-swap of [`Store::commit_transition`].
//!
//! Design: docs/design/storage.md (claims and leases)

use crate::events::{self, EventKind, EventStream, NewEvent};
use crate::{Backend, Result, RunId, SessionId, Store, Timestamp, parse_id, runs};
use serde_json::json;
use std::time::Duration;

/// A claim on a piece of work: who holds it and for how long from when it is written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Lease {
    /// The holder (a server's id).
    pub owner: String,
    /// How long it lasts without renewal.
    pub duration: Duration,
}

macro_rules! free_run {
    () => {
        "SELECT id, status, cancel_requested FROM planning_runs
         WHERE (status = 'queued' AND cancel_requested = 0)
            OR (status = 'running' AND (lease_until IS NULL OR lease_until < $1))
         ORDER BY id LIMIT 1"
    };
}

/// The session in status `$1` that has waited longest (`updated_at`) and whose lease is free
/// or lapsed before `$2`, with `$lock` (empty on SQLite) locking the rows it considers. Each
/// half comes from its own partial index (migrations sqlite/0009, postgres/0008) and stops at
/// its first row: one query with `lease_until IS NULL OR lease_until < $2` walked every
/// session whose lease is held, and on PostgreSQL visited each row (a row to be locked is
/// read from the table). A lapsed lease (a dead server's work) competes by age with the free
/// ones, so it is never starved by them.
macro_rules! free_session {
    ($lock:literal) => {
        concat!(
            "SELECT id FROM (
               SELECT * FROM (SELECT id, updated_at FROM sessions
                              WHERE status = $1 AND lease_until IS NULL
                              ORDER BY updated_at, id LIMIT 1 ",
            $lock,
            ") AS free
               UNION ALL
               SELECT * FROM (SELECT id, updated_at FROM sessions
                              WHERE status = $1 AND lease_until < $2
                              ORDER BY updated_at, id LIMIT 1 ",
            $lock,
            ") AS lapsed
             ) AS c ORDER BY updated_at, id LIMIT 1"
        )
    };
}

/// The end of a lease of `lease` from `now` (unix ms).
pub(crate) fn until(now: Timestamp, lease: Duration) -> i64 {
    now.0
        .saturating_add(i64::try_from(lease.as_millis()).unwrap_or(i64::MAX))
}

impl Store {
    /// Takes the oldest queued planning run (or a running one whose lease ran out: its solver
    /// is gone) for `owner` until `lease` from now: it becomes `running`, one more attempt,
    /// with a `status` event. A run found with a lapsed lease and a cancellation request is
    /// cancelled instead. `None`: nothing to take.
    #[tracing::instrument(skip_all, fields(owner))]
    pub async fn claim_run(
        &self,
        owner: &str,
        lease: Duration,
    ) -> Result<Option<crate::PlanningRun>> {
        let sql = match self.backend {
            Backend::Sqlite => free_run!(),
            Backend::Postgres => concat!(free_run!(), " FOR UPDATE SKIP LOCKED"),
        };
        // Each pass either takes a run or finishes a cancelled one, so this ends.
        loop {
            let now = Timestamp::now();
            // A look on a reading connection first: with no run to take (the usual case of a
            // loop that also claims sessions) the writer is not held up for nothing.
            let any: Option<(String, String, i64)> = sqlx::query_as(free_run!())
                .bind(now.0)
                .fetch_optional(&self.pool)
                .await?;
            if any.is_none() {
                return Ok(None);
            }
            let mut tx = self.write_tx().await?;
            let found: Option<(String, String, i64)> = sqlx::query_as(sql)
                .bind(now.0)
                .fetch_optional(&mut *tx)
                .await?;
            let Some((id_text, status, cancel)) = found else {
                return Ok(None);
            };
            let id: RunId = parse_id("planning run", &id_text)?;
            let stream = EventStream::Run(id);
            if status == "running" {
                if cancel != 0 {
                    sqlx::query(
                        "UPDATE planning_runs SET status = 'cancelled', finished_at = $1,
                                updated_at = $1, lease_owner = NULL, lease_until = NULL
                         WHERE id = $2",
                    )
                    .bind(now.0)
                    .bind(&id_text)
                    .execute(&mut *tx)
                    .await?;
                    let e = NewEvent::new(EventKind::Status, json!({"status": "cancelled"}));
                    events::append(self.backend, &mut tx, stream, &e, now).await?;
                    tx.commit().await?;
                    continue;
                }
                let e = NewEvent::new(
                    EventKind::Status,
                    json!({"status": "queued", "reason": "the server stopped while solving"}),
                );
                events::append(self.backend, &mut tx, stream, &e, now).await?;
            }
            sqlx::query(
                "UPDATE planning_runs
                 SET status = 'running', attempts = attempts + 1, started_at = $1,
                     updated_at = $1, lease_owner = $2, lease_until = $3
                 WHERE id = $4",
            )
            .bind(now.0)
            .bind(owner)
            .bind(until(now, lease))
            .bind(&id_text)
            .execute(&mut *tx)
            .await?;
            let run = runs::fetch(&mut tx, id).await?;
            let e = NewEvent::new(
                EventKind::Status,
                json!({"status": "running", "attempt": run.attempts}),
            );
            events::append(self.backend, &mut tx, stream, &e, now).await?;
            tx.commit().await?;
            return Ok(Some(run));
        }
    }

    /// Extends `owner`'s lease on a running run. `None`: the lease is lost (it ran out and
    /// another server took the run, or the run is over) and the solver must stop; otherwise
    /// whether a client asked to cancel the run.
    pub async fn renew_run(&self, id: RunId, owner: &str, lease: Duration) -> Result<Option<bool>> {
        let now = Timestamp::now();
        let renewed: Option<i64> = sqlx::query_scalar(
            "UPDATE planning_runs SET lease_until = $1
             WHERE id = $2 AND status = 'running' AND lease_owner = $3
             RETURNING cancel_requested",
        )
        .bind(until(now, lease))
        .bind(id.to_string())
        .bind(owner)
        .fetch_optional(&self.writer)
        .await?;
        Ok(renewed.map(|c| c != 0))
    }

    /// Takes the session in `status` (an automatic stage) that waited longest and whose lease
    /// is free, for `owner` until `lease` from now; returns it with its revision. `None`:
    /// nothing to take.
    #[tracing::instrument(skip_all, fields(owner))]
    pub async fn claim_session(
        &self,
        status: crate::SessionStatus,
        owner: &str,
        lease: Duration,
    ) -> Result<Option<(SessionId, i64)>> {
        // One statement, the find as its subquery: one round trip to the database, and on
        // SQLite no transaction holding the writer while it is built.
        let sql = match self.backend {
            Backend::Sqlite => concat!(
                "UPDATE sessions SET lease_owner = $3, lease_until = $4 WHERE id = (",
                free_session!(""),
                ") RETURNING id, revision"
            ),
            Backend::Postgres => concat!(
                "UPDATE sessions SET lease_owner = $3, lease_until = $4 WHERE id = (",
                free_session!("FOR UPDATE SKIP LOCKED"),
                ") RETURNING id, revision"
            ),
        };
        let now = Timestamp::now();
        let mut conn = self.writes.take(&self.writer).await?;
        let found: Option<(String, i64)> = sqlx::query_as(sql)
            .bind(status.as_str())
            .bind(now.0)
            .bind(owner)
            .bind(until(now, lease))
            .fetch_optional(&mut *conn)
            .await?;
        self.writes.put(conn);
        let Some((id_text, revision)) = found else {
            return Ok(None);
        };
        Ok(Some((parse_id("session", &id_text)?, revision)))
    }

    /// Extends `owner`'s lease on a session still at `revision`. `false`: the lease is lost or
    /// the session moved on (an operator's action, another server's commit): the stage's
    /// result would be stale, so its worker stops.
    pub async fn renew_session(
        &self,
        id: SessionId,
        owner: &str,
        revision: i64,
        lease: Duration,
    ) -> Result<bool> {
        let now = Timestamp::now();
        let mut conn = self.writes.take(&self.writer).await?;
        let done = sqlx::query(
            "UPDATE sessions SET lease_until = $1
             WHERE id = $2 AND lease_owner = $3 AND revision = $4",
        )
        .bind(until(now, lease))
        .bind(id.to_string())
        .bind(owner)
        .bind(revision)
        .execute(&mut *conn)
        .await?;
        self.writes.put(conn);
        Ok(done.rows_affected() == 1)
    }

    /// Gives up `owner`'s lease on a session without committing anything (the server is
    /// stopping): another server may take the stage at once.
    pub async fn release_session(&self, id: SessionId, owner: &str) -> Result<()> {
        sqlx::query(
            "UPDATE sessions SET lease_owner = NULL, lease_until = NULL
             WHERE id = $1 AND lease_owner = $2",
        )
        .bind(id.to_string())
        .bind(owner)
        .execute(&self.writer)
        .await?;
        Ok(())
    }

    /// Frees every lease at once: for a server that knows it is the database's only user (a
    /// SQLite file is served by one process), so that work a crashed predecessor held is
    /// taken up at start rather than when its leases run out.
    pub async fn free_all_leases(&self) -> Result<()> {
        let mut tx = self.write_tx().await?;
        sqlx::query(
            "UPDATE planning_runs SET lease_until = NULL
             WHERE status = 'running' AND lease_until IS NOT NULL",
        )
        .execute(&mut *tx)
        .await?;
        sqlx::query("UPDATE sessions SET lease_until = NULL WHERE lease_until IS NOT NULL")
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(())
    }

    /// How many planning runs wait for a solver (on every server).
    pub async fn queued_runs(&self) -> Result<i64> {
        Ok(
            sqlx::query_scalar("SELECT COUNT(*) FROM planning_runs WHERE status = 'queued'")
                .fetch_one(&self.pool)
                .await?,
        )
    }
}
