//! `/api/v1/libraries`: HPOM domain libraries as immutable JSON documents.
//!
//! A library is an HPOM domain library document (format `hpom-library`), checked by the HPOM
//! core ([`hpom::check_library`]): every fault comes back at once as a 422 with its JSON
//! pointer. It is stored under its `name` and the version given by `?version=` (default `1`).

use super::{PageInfo, PageQuery, time};
use crate::audit::Audited;
use crate::error::{ApiError, Problem};
use crate::extract::{ApiJson, ApiPath, ApiQuery};
use crate::state::AppState;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::{Extension, Json};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use store::{Created, Library, LibraryId, LibrarySummary};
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

/// The query of the list.
#[derive(Clone, Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct LibraryQuery {
    /// Only versions of the library of this name.
    pub name: Option<String>,
    /// At most this many items (1 to 200, default 50).
    #[param(minimum = 1, maximum = 200)]
    pub limit: Option<u32>,
    /// The `next` cursor of the previous page.
    pub before: Option<Uuid>,
}

/// The query of library creation.
#[derive(Clone, Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct CreateLibraryQuery {
    /// The version to store the document under (1 to 100 characters; default `1`). The
    /// document's own `version` is its format version, so the stored version is named here.
    #[param(min_length = 1, max_length = 100, pattern = r"\S")]
    pub version: Option<String>,
}

/// Stores a library version. The same name, version and document again is a no-op (200);
/// the same name and version with another document is refused (409): versions are immutable.
#[utoipa::path(post, path = "/api/v1/libraries", operation_id = "create_library", tag = "libraries",
    params(CreateLibraryQuery), request_body(content = Object, description = "An HPOM domain library (format hpom-library)"),
    responses(
        (status = 201, description = "Stored", body = LibraryView,
            headers(("location" = String, description = "The new version's URL"))),
        (status = 200, description = "This exact version was already stored", body = LibraryView),
        (status = 400, description = "Malformed JSON", body = Problem),
        (status = 409, description = "The version exists with another document (code library_version_exists)", body = Problem),
        (status = 413, description = "Body over the limit", body = Problem),
        (status = 415, description = "Not JSON", body = Problem),
        (status = 422, description = "Not a valid library (code invalid_library, every fault's JSON pointer in details.errors)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn create(
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<CreateLibraryQuery>,
    ApiJson(body): ApiJson<Value>,
) -> Result<Response, ApiError> {
    let created = crate::catalog::store_library(
        &state.store,
        &state.config.document_limits,
        body,
        q.version.as_deref(),
    )
    .await?;
    let note = |what: String, lib: &store::Library| {
        Extension(Audited {
            what: format!("{what} library {} version {}", lib.name, lib.version),
            resource: Some(format!("/api/v1/libraries/{}", lib.id)),
            ..Audited::default()
        })
    };
    Ok(match created {
        Created::New(lib) => {
            let mut headers = HeaderMap::new();
            if let Ok(v) = HeaderValue::from_str(&format!("/api/v1/libraries/{}", lib.id)) {
                headers.insert(header::LOCATION, v);
            }
            let audited = note("stored".into(), &lib);
            (
                StatusCode::CREATED,
                headers,
                audited,
                Json(LibraryView::from(lib)),
            )
                .into_response()
        }
        Created::Existing(lib) => {
            let audited = note("the same body again for".into(), &lib);
            (StatusCode::OK, audited, Json(LibraryView::from(lib))).into_response()
        }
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
