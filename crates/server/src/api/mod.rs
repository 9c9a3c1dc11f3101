//! The handlers of `/api/v1`, one module per resource, and the types they exchange.

pub mod audit;
pub mod compare;
pub mod console;
pub mod diff;
pub mod events;
pub mod execution;
pub mod health;
pub mod jobs;
pub mod libraries;
pub mod margins;
pub mod plan;
pub mod sessions;
pub mod stages;
pub mod terrains;
pub mod timeline;
pub mod uplink;
pub mod validate;

use serde::{Deserialize, Serialize};
use store::{MAX_PAGE, PageRequest, Timestamp};
use utoipa::{IntoParams, ToSchema};
use uuid::Uuid;

use crate::error::ApiError;

/// The default page size of lists.
pub const DEFAULT_PAGE: u32 = 50;

/// A time as RFC 3339 UTC with milliseconds (`2026-12-12T10:00:00.123Z`).
pub fn time(ts: Timestamp) -> String {
    crate::sessions::iso_millis(ts)
}

/// The query of a paginated list.
#[derive(Clone, Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct PageQuery {
    /// At most this many items (1 to 200, default 50).
    #[param(minimum = 1, maximum = 200)]
    pub limit: Option<u32>,
    /// The `next` cursor of the previous page: only items older than it.
    pub before: Option<Uuid>,
}

impl PageQuery {
    /// The store's page request, refusing a limit out of range.
    pub fn request(&self) -> Result<PageRequest, ApiError> {
        let limit = self.limit.unwrap_or(DEFAULT_PAGE);
        if !(1..=MAX_PAGE).contains(&limit) {
            return Err(ApiError::bad_request(
                "invalid_query",
                format!("limit must be from 1 to {MAX_PAGE}, found {limit}"),
            ));
        }
        Ok(PageRequest {
            limit,
            before: self.before,
        })
    }
}

/// The cursor part of a page.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct PageInfo {
    /// Pass as `before` to get the next (older) page; null on the last page.
    pub next: Option<Uuid>,
}
