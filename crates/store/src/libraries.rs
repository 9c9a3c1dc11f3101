//! Libraries: immutable versions of HPOM domain libraries, stored as JSON documents.

use crate::{LibraryId, Page, PageRequest, Result, Store, StoreError, Timestamp};
use crate::{parse_id, parse_json};
use serde_json::Value;

/// A library version to store.
#[derive(Clone, Debug, PartialEq)]
pub struct NewLibrary {
    /// The library's name.
    pub name: String,
    /// The version.
    pub version: String,
    /// The whole document.
    pub body: Value,
}

/// A stored library version.
#[derive(Clone, Debug, PartialEq)]
pub struct Library {
    /// Its id.
    pub id: LibraryId,
    /// The library's name.
    pub name: String,
    /// The version.
    pub version: String,
    /// The whole document.
    pub body: Value,
    /// When it was stored.
    pub created_at: Timestamp,
}

/// A library version without its body, for lists.
#[derive(Clone, Debug, PartialEq)]
pub struct LibrarySummary {
    /// Its id.
    pub id: LibraryId,
    /// The library's name.
    pub name: String,
    /// The version.
    pub version: String,
    /// When it was stored.
    pub created_at: Timestamp,
}

/// Whether a write made a new row or found the same content already stored.
#[derive(Clone, Debug, PartialEq)]
pub enum Created<T> {
    /// A new row.
    New(T),
    /// The same content was already stored: nothing was written.
    Existing(T),
}

impl<T> Created<T> {
    /// The row, new or not.
    pub fn into_inner(self) -> T {
        match self {
            Created::New(t) | Created::Existing(t) => t,
        }
    }
}

#[derive(sqlx::FromRow)]
struct Row {
    id: String,
    name: String,
    version: String,
    body: String,
    created_at: i64,
}

impl Row {
    fn into_library(self) -> Result<Library> {
        Ok(Library {
            id: parse_id("library", &self.id)?,
            body: parse_json("library body", &self.body)?,
            name: self.name,
            version: self.version,
            created_at: Timestamp(self.created_at),
        })
    }
}

#[derive(sqlx::FromRow)]
struct SummaryRow {
    id: String,
    name: String,
    version: String,
    created_at: i64,
}

impl Store {
    /// Stores a library version. Storing a `(name, version)` that exists with an equal body
    /// returns the stored one as [`Created::Existing`]; with another body it is
    /// [`StoreError::LibraryVersionExists`].
    #[tracing::instrument(skip_all, fields(name = %new.name, version = %new.version))]
    pub async fn create_library(&self, new: NewLibrary) -> Result<Created<Library>> {
        let mut tx = self.write_tx().await?;
        let existing: Option<Row> = sqlx::query_as(
            "SELECT id, name, version, body, created_at FROM libraries
             WHERE name = $1 AND version = $2",
        )
        .bind(&new.name)
        .bind(&new.version)
        .fetch_optional(&mut *tx)
        .await?;
        if let Some(row) = existing {
            let lib = row.into_library()?;
            return if lib.body == new.body {
                Ok(Created::Existing(lib))
            } else {
                Err(StoreError::LibraryVersionExists {
                    name: new.name,
                    version: new.version,
                    id: lib.id,
                })
            };
        }
        let lib = Library {
            id: LibraryId::new(),
            name: new.name,
            version: new.version,
            body: new.body,
            created_at: Timestamp::now(),
        };
        // Another server may store the same name and version between the read above and
        // this insert (several servers on one PostgreSQL database): then nothing is
        // inserted, and the row that won is compared as if it had been read first.
        let inserted = sqlx::query(
            "INSERT INTO libraries (id, name, version, body, created_at) VALUES ($1, $2, $3, $4, $5)
             ON CONFLICT (name, version) DO NOTHING",
        )
        .bind(lib.id.to_string())
        .bind(&lib.name)
        .bind(&lib.version)
        .bind(lib.body.to_string())
        .bind(lib.created_at.0)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        tx.commit().await?;
        if inserted == 1 {
            return Ok(Created::New(lib));
        }
        let winner = self.find_library(&lib.name, &lib.version).await?;
        if winner.body == lib.body {
            Ok(Created::Existing(winner))
        } else {
            Err(StoreError::LibraryVersionExists {
                name: lib.name,
                version: lib.version,
                id: winner.id,
            })
        }
    }

    /// The library version with this id.
    #[tracing::instrument(skip_all, fields(%id))]
    pub async fn get_library(&self, id: LibraryId) -> Result<Library> {
        let row: Option<Row> = sqlx::query_as(
            "SELECT id, name, version, body, created_at FROM libraries WHERE id = $1",
        )
        .bind(id.to_string())
        .fetch_optional(&self.pool)
        .await?;
        row.ok_or_else(|| StoreError::NotFound {
            what: "library",
            id: id.to_string(),
        })?
        .into_library()
    }

    /// The library version with this name and version.
    #[tracing::instrument(skip_all, fields(%name, %version))]
    pub async fn find_library(&self, name: &str, version: &str) -> Result<Library> {
        let row: Option<Row> = sqlx::query_as(
            "SELECT id, name, version, body, created_at FROM libraries
             WHERE name = $1 AND version = $2",
        )
        .bind(name)
        .bind(version)
        .fetch_optional(&self.pool)
        .await?;
        row.ok_or_else(|| StoreError::NotFound {
            what: "library",
            id: format!("{name} version {version}"),
        })?
        .into_library()
    }

    /// Library versions, newest first, optionally only those of one name.
    #[tracing::instrument(skip_all)]
    pub async fn list_libraries(
        &self,
        name: Option<&str>,
        page: PageRequest,
    ) -> Result<Page<LibrarySummary>> {
        let rows: Vec<SummaryRow> = sqlx::query_as(
            "SELECT id, name, version, created_at FROM libraries
             WHERE ($1 IS NULL OR name = $1) AND ($2 IS NULL OR id < $2)
             ORDER BY id DESC LIMIT $3",
        )
        .bind(name)
        .bind(page.sql_before())
        .bind(page.sql_limit() + 1)
        .fetch_all(&self.pool)
        .await?;
        let items = rows
            .into_iter()
            .map(|r| {
                Ok(LibrarySummary {
                    id: parse_id("library", &r.id)?,
                    name: r.name,
                    version: r.version,
                    created_at: Timestamp(r.created_at),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Page::from_rows(items, &page, |l| l.id.0))
    }
}
