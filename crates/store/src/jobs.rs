//! Jobs: a scenario over one library version, with planner limits.

use crate::{JobId, LibraryId, Page, PageRequest, Result, Store, StoreError, Timestamp};
use crate::{parse_id, parse_json};
use serde_json::Value;

/// A job to store.
#[derive(Clone, Debug, PartialEq)]
pub struct NewJob {
    /// The library version the scenario is written against.
    pub library: LibraryId,
    /// A name for people, if given.
    pub name: Option<String>,
    /// The scenario document.
    pub scenario: Value,
    /// The planner limits.
    pub limits: Value,
}

/// A stored job.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    /// Its id.
    pub id: JobId,
    /// The library version.
    pub library: LibraryId,
    /// A name for people, if given.
    pub name: Option<String>,
    /// The scenario document.
    pub scenario: Value,
    /// The planner limits.
    pub limits: Value,
    /// When it was stored.
    pub created_at: Timestamp,
}

/// A job without its scenario, for lists.
#[derive(Clone, Debug, PartialEq)]
pub struct JobSummary {
    /// Its id.
    pub id: JobId,
    /// The library version.
    pub library: LibraryId,
    /// A name for people, if given.
    pub name: Option<String>,
    /// When it was stored.
    pub created_at: Timestamp,
}

#[derive(sqlx::FromRow)]
struct Row {
    id: String,
    library_id: String,
    name: Option<String>,
    scenario: String,
    limits: String,
    created_at: i64,
}

#[derive(sqlx::FromRow)]
struct SummaryRow {
    id: String,
    library_id: String,
    name: Option<String>,
    created_at: i64,
}

impl Store {
    /// Stores a job. Its library must exist ([`StoreError::NotFound`] otherwise).
    #[tracing::instrument(skip_all)]
    pub async fn create_job(&self, new: NewJob) -> Result<Job> {
        let job = Job {
            id: JobId::new(),
            library: new.library,
            name: new.name,
            scenario: new.scenario,
            limits: new.limits,
            created_at: Timestamp::now(),
        };
        let done = sqlx::query(
            "INSERT INTO jobs (id, library_id, name, scenario, limits, created_at)
             SELECT $1, id, $2, $3, $4, $5 FROM libraries WHERE id = $6",
        )
        .bind(job.id.to_string())
        .bind(&job.name)
        .bind(job.scenario.to_string())
        .bind(job.limits.to_string())
        .bind(job.created_at.0)
        .bind(job.library.to_string())
        .execute(&self.writer)
        .await?;
        if done.rows_affected() == 0 {
            return Err(StoreError::NotFound {
                what: "library",
                id: job.library.to_string(),
            });
        }
        Ok(job)
    }

    /// The job with this id.
    #[tracing::instrument(skip_all, fields(%id))]
    pub async fn get_job(&self, id: JobId) -> Result<Job> {
        let row: Option<Row> = sqlx::query_as(
            "SELECT id, library_id, name, scenario, limits, created_at FROM jobs WHERE id = $1",
        )
        .bind(id.to_string())
        .fetch_optional(&self.pool)
        .await?;
        let r = row.ok_or_else(|| StoreError::NotFound {
            what: "job",
            id: id.to_string(),
        })?;
        Ok(Job {
            id: parse_id("job", &r.id)?,
            library: parse_id("library", &r.library_id)?,
            name: r.name,
            scenario: parse_json("job scenario", &r.scenario)?,
            limits: parse_json("job limits", &r.limits)?,
            created_at: Timestamp(r.created_at),
        })
    }

    /// Jobs, newest first.
    #[tracing::instrument(skip_all)]
    pub async fn list_jobs(&self, page: PageRequest) -> Result<Page<JobSummary>> {
        let rows: Vec<SummaryRow> = sqlx::query_as(
            "SELECT id, library_id, name, created_at FROM jobs
             WHERE ($1 IS NULL OR id < $1) ORDER BY id DESC LIMIT $2",
        )
        .bind(page.sql_before())
        .bind(page.sql_limit() + 1)
        .fetch_all(&self.pool)
        .await?;
        let items = rows
            .into_iter()
            .map(|r| {
                Ok(JobSummary {
                    id: parse_id("job", &r.id)?,
                    library: parse_id("library", &r.library_id)?,
                    name: r.name,
                    created_at: Timestamp(r.created_at),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Page::from_rows(items, &page, |j| j.id.0))
    }
}
