//! `GET /api/v1/stages`: the stages a session passes through, from [`hpom::Stage`], so that
//! clients (the operator console) name them as the server does.

use axum::Json;
use hpom::Stage;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Who moves a session on from a stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum StageKind {
    /// The session waits here for the operator (stages 1 and 2, awaiting revision), or has
    /// ended (accepted, cancelled, failed).
    Operator,
    /// A worker runs the stage and the next follows by itself (stages 3 to 7).
    Automatic,
}

/// One stage.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct StageInfo {
    /// The `stage` of a session (`operation_planning`).
    pub id: String,
    /// Its number in SPEC §4 (1 to 7), or null for `awaiting_revision`, `accepted`,
    /// `cancelled` and `failed`.
    #[schema(required = true, minimum = 1, maximum = 7)]
    pub number: Option<u8>,
    /// Its name for people (`Operation planning`).
    pub label: String,
    /// `operator` or `automatic`.
    pub kind: StageKind,
}

impl From<Stage> for StageInfo {
    fn from(stage: Stage) -> Self {
        StageInfo {
            id: stage.name().to_string(),
            number: stage.number(),
            label: stage.label().to_string(),
            kind: if stage.is_automatic() {
                StageKind::Automatic
            } else {
                StageKind::Operator
            },
        }
    }
}

/// Every stage: the seven of SPEC §4 in order, then `awaiting_revision`, `accepted`,
/// `cancelled` and `failed`.
#[utoipa::path(get, path = "/api/v1/stages", operation_id = "list_stages", tag = "sessions",
    responses((status = 200, description = "Every stage, the seven numbered ones first", body = [StageInfo])),
    security(("bearer" = [])))]
pub async fn list() -> Json<Vec<StageInfo>> {
    Json(Stage::ALL.into_iter().map(StageInfo::from).collect())
}
