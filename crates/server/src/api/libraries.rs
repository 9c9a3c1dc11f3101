//! `/api/v1/libraries`: HPOM domain libraries as immutable JSON documents.
//!
//! Until the HPOM core exists, a library is any JSON object with a string `name` and a string
//! `version`; the rest is stored as sent. The core's validation (422 with JSON-pointer paths)
//! will plug into [`check_document`].

use super::{PageInfo, PageQuery, time};
use crate::error::{ApiError, Problem};
use crate::extract::{ApiJson, ApiPath, ApiQuery};
use crate::state::AppState;
use axum::Json;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use store::{Created, Library, LibraryId, LibrarySummary, NewLibrary};
use utoipa::{IntoParams, ToSchema};
use uuid::Uuid;

/// A stored library version.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct LibraryView {
    /// The id of this version.
    pub id: Uuid,
    /// The library's name.
    pub name: String,
    /// The version.
    pub version: String,
    /// When it was stored.
    pub created_at: String,
    /// The document as it was sent.
    #[schema(value_type = Object)]
    pub body: Value,
}

impl From<Library> for LibraryView {
    fn from(l: Library) -> Self {
        LibraryView {
            id: l.id.0,
            name: l.name,
            version: l.version,
            created_at: time(l.created_at),
            body: l.body,
        }
    }
}

/// A library version in a list (without its document).
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct LibrarySummaryView {
    /// The id of this version.
    pub id: Uuid,
    /// The library's name.
    pub name: String,
    /// The version.
    pub version: String,
    /// When it was stored.
    pub created_at: String,
}

impl From<LibrarySummary> for LibrarySummaryView {
    fn from(l: LibrarySummary) -> Self {
        LibrarySummaryView {
            id: l.id.0,
            name: l.name,
            version: l.version,
            created_at: time(l.created_at),
        }
    }
}

/// A page of library versions, newest first.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct LibraryList {
    /// The versions.
    pub items: Vec<LibrarySummaryView>,
    /// The cursor of the next page.
    #[serde(flatten)]
    pub page: PageInfo,
}

/// A library document: any JSON object with a `name` and a `version` (for now; the HPOM core
/// will define and check the rest). Other fields are allowed and stored as sent.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct LibraryDocument {
    /// The library's name (1 to 200 characters).
    pub name: String,
    /// The version (1 to 100 characters).
    pub version: String,
}

/// The query of the list.
#[derive(Clone, Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct LibraryQuery {
    /// Only versions of the library of this name.
    pub name: Option<String>,
    /// At most this many items (1 to 200, default 50).
    pub limit: Option<u32>,
    /// The `next` cursor of the previous page.
    pub before: Option<Uuid>,
}

/// Checks a library document and returns its name and version.
///
/// This is where the HPOM core's validation will go (its errors become 422 with the JSON
/// pointers of the faults); today it checks only the `name` and `version`.
pub fn check_document(body: &Value) -> Result<(String, String), ApiError> {
    let Some(obj) = body.as_object() else {
        return Err(ApiError::invalid_field(
            "invalid_library",
            "",
            "a library is a JSON object",
        ));
    };
    let field = |key: &str, max: usize| -> Result<String, ApiError> {
        match obj.get(key) {
            Some(Value::String(s)) if !s.trim().is_empty() && s.chars().count() <= max => {
                Ok(s.clone())
            }
            Some(Value::String(_)) => Err(ApiError::invalid_field(
                "invalid_library",
                &format!("/{key}"),
                format!("must be a non-empty string of at most {max} characters"),
            )),
            Some(_) => Err(ApiError::invalid_field(
                "invalid_library",
                &format!("/{key}"),
                "must be a string",
            )),
            None => Err(ApiError::invalid_field(
                "invalid_library",
                &format!("/{key}"),
                "is required",
            )),
        }
    };
    Ok((field("name", 200)?, field("version", 100)?))
}

/// Stores a library version. The same name, version and document again is a no-op (200);
/// the same name and version with another document is refused (409): versions are immutable.
#[utoipa::path(post, path = "/api/v1/libraries", operation_id = "create_library", tag = "libraries",
    request_body = LibraryDocument,
    responses(
        (status = 201, description = "Stored", body = LibraryView,
            headers(("location" = String, description = "The new version's URL"))),
        (status = 200, description = "This exact version was already stored", body = LibraryView),
        (status = 400, description = "Malformed JSON", body = Problem),
        (status = 409, description = "The version exists with another document (code library_version_exists)", body = Problem),
        (status = 413, description = "Body over the limit", body = Problem),
        (status = 415, description = "Not JSON", body = Problem),
        (status = 422, description = "Not a library document (code invalid_library)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn create(
    State(state): State<AppState>,
    ApiJson(body): ApiJson<Value>,
) -> Result<Response, ApiError> {
    let (name, version) = check_document(&body)?;
    let created = state
        .store
        .create_library(NewLibrary {
            name,
            version,
            body,
        })
        .await?;
    Ok(match created {
        Created::New(lib) => {
            let mut headers = HeaderMap::new();
            if let Ok(v) = HeaderValue::from_str(&format!("/api/v1/libraries/{}", lib.id)) {
                headers.insert(header::LOCATION, v);
            }
            (StatusCode::CREATED, headers, Json(LibraryView::from(lib))).into_response()
        }
        Created::Existing(lib) => (StatusCode::OK, Json(LibraryView::from(lib))).into_response(),
    })
}

/// Lists library versions, newest first.
#[utoipa::path(get, path = "/api/v1/libraries", operation_id = "list_libraries", tag = "libraries", params(LibraryQuery),
    responses(
        (status = 200, description = "A page of versions", body = LibraryList),
        (status = 400, description = "Bad query (code invalid_query)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn list(
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<LibraryQuery>,
) -> Result<Json<LibraryList>, ApiError> {
    let page = PageQuery {
        limit: q.limit,
        before: q.before,
    }
    .request()?;
    let found = state.store.list_libraries(q.name.as_deref(), page).await?;
    Ok(Json(LibraryList {
        items: found.items.into_iter().map(Into::into).collect(),
        page: PageInfo { next: found.next },
    }))
}

/// One library version, with its document.
#[utoipa::path(get, path = "/api/v1/libraries/{id}", operation_id = "get_library", tag = "libraries",
    params(("id" = Uuid, Path, description = "The version's id")),
    responses(
        (status = 200, description = "The version", body = LibraryView),
        (status = 400, description = "Not a UUID (code invalid_id)", body = Problem),
        (status = 404, description = "No such version", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn get(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<LibraryId>,
) -> Result<Json<LibraryView>, ApiError> {
    Ok(Json(state.store.get_library(id).await?.into()))
}
