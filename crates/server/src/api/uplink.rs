//! The uplink of an accepted session: `GET /api/v1/sessions/{id}/uplink` (the packages the
//! commands are sent in, each inside one communication window and on board before its
//! first command, with every window's capacity and use), `GET .../uplink/{k}/seq.json` (a
//! package as NASA-AMMOS SeqJSON) and `GET .../uplink/day.seq.json` (the whole day). The
//! packing and the formats are [`hpom::uplink`] and [`hpom::seqjson`]; design:
//! docs/design/commanding.md.

use crate::error::{ApiError, Problem};
use crate::extract::ApiPath;
use crate::sessions::{AcceptedCommands, SeqJsonPart};
use crate::state::AppState;
use axum::Json;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use store::SessionId;
use utoipa::ToSchema;
use uuid::Uuid;

/// One uplink package (the schema of [`hpom::run::UplinkPackage`]).
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct UplinkPackageView {
    /// 1-based, in time order.
    #[schema(minimum = 1)]
    pub package: usize,
    /// The communication window it is sent in (0-based).
    #[schema(minimum = 0)]
    pub window: usize,
    /// Uplink start, ISO 8601 UTC with milliseconds.
    pub uplink_start: String,
    /// Uplink end: its bytes over the window's rate after the start; at least the
    /// library's lead time before its first command.
    pub uplink_end: String,
    /// Size with the per-package overhead, bytes.
    #[schema(minimum = 0)]
    pub bytes: u64,
    /// The commands it carries, by `seq`, in time order.
    pub commands: Vec<usize>,
    /// SHA-256 of its own rows of `commands.csv` under the same header.
    pub sha256: String,
    /// What its window can carry in all, bytes.
    #[schema(minimum = 0)]
    pub window_capacity_bytes: u64,
    /// The window's uplink rate, bits per second.
    pub uplink_bps: f64,
}

impl From<hpom::run::UplinkPackage> for UplinkPackageView {
    fn from(p: hpom::run::UplinkPackage) -> UplinkPackageView {
        UplinkPackageView {
            package: p.package,
            window: p.window,
            uplink_start: p.uplink_start,
            uplink_end: p.uplink_end,
            bytes: p.bytes,
            commands: p.commands,
            sha256: p.sha256,
            window_capacity_bytes: p.window_capacity_bytes,
            uplink_bps: p.uplink_bps,
        }
    }
}

/// A communication window as the uplink uses it.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct UplinkWindowView {
    /// The window (0-based, the scenario's order).
    #[schema(minimum = 0)]
    pub window: usize,
    /// Its start, ISO 8601 UTC with milliseconds.
    pub start: String,
    /// Its end.
    pub end: String,
    /// What it can carry in all, bytes: its length times its rate over 8.
    #[schema(minimum = 0)]
    pub capacity_bytes: u64,
    /// The bytes of the packages sent in it.
    #[schema(minimum = 0)]
    pub used_bytes: u64,
    /// Its uplink rate, bits per second (0: no uplink).
    pub uplink_bps: f64,
}

/// The uplink of the accepted commands.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct UplinkView {
    /// The session.
    pub session: Uuid,
    /// The (session-global) iteration whose fine plan it is.
    pub iteration: i64,
    /// The packages in time order; every command of `GET .../commands` is in exactly one
    /// (empty when the library has no command dictionary).
    pub packages: Vec<UplinkPackageView>,
    /// SHA-256 of the uplink manifest (`package,window,uplink_start,uplink_end,bytes,
    /// commands,sha256` per package); null without packages.
    pub uplink_sha256: Option<String>,
    /// SHA-256 of the `commands.csv` bytes: what a sign-off signs.
    pub commands_sha256: String,
    /// Every communication window of the job, with its capacity and use.
    pub windows: Vec<UplinkWindowView>,
}

/// An uplink package's hash.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct PackageHash {
    /// The package (1-based).
    #[schema(minimum = 1)]
    pub package: usize,
    /// SHA-256 of its own rows of `commands.csv`.
    pub sha256: String,
}

/// The hashes of `packages`.
pub fn package_hashes(packages: &[hpom::run::UplinkPackage]) -> Vec<PackageHash> {
    packages
        .iter()
        .map(|p| PackageHash {
            package: p.package,
            sha256: p.sha256.clone(),
        })
        .collect()
}

fn uplink_view(id: SessionId, c: AcceptedCommands) -> UplinkView {
    UplinkView {
        session: id.0,
        iteration: c.iteration,
        packages: c.packages.into_iter().map(Into::into).collect(),
        uplink_sha256: c.uplink_sha256,
        commands_sha256: c.sha256,
        windows: c
            .windows
            .into_iter()
            .map(|w| UplinkWindowView {
                window: w.window,
                start: w.start,
                end: w.end,
                capacity_bytes: w.capacity_bytes,
                used_bytes: w.used_bytes,
                uplink_bps: w.uplink_bps,
            })
            .collect(),
    }
}

/// The uplink packages of the accepted commands, their hashes and the windows' use.
#[utoipa::path(get, path = "/api/v1/sessions/{id}/uplink", operation_id = "get_uplink", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id")),
    responses(
        (status = 200, description = "The packages in time order, their hashes and every window's capacity and use", body = UplinkView),
        (status = 400, description = "Not a UUID (code invalid_id)", body = Problem),
        (status = 404, description = "No such session", body = Problem),
        (status = 409, description = "Not accepted (code not_accepted)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn get(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<SessionId>,
) -> Result<Json<UplinkView>, ApiError> {
    Ok(Json(uplink_view(id, state.sessions.commands(id).await?)))
}

/// Uplink package `k` as a NASA-AMMOS SeqJSON sequence (`{name}-package-{k}`): one command
/// step per command with its stem, absolute time tag and typed arguments; the package's
/// window, uplink times, size and hash in the metadata.
#[utoipa::path(get, path = "/api/v1/sessions/{id}/uplink/{k}/seq.json", operation_id = "get_package_seqjson", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id"),
        ("k" = u64, Path, minimum = 1, description = "The package, from 1")),
    responses(
        (status = 200, description = "The package as SeqJSON (seq-json-schema 1.3)", body = Object, content_type = "application/json"),
        (status = 400, description = "Not a UUID or not a whole number (code invalid_id)", body = Problem),
        (status = 404, description = "No such session, or no such package", body = Problem),
        (status = 409, description = "Not accepted (code not_accepted)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn package_seqjson(
    State(state): State<AppState>,
    ApiPath((id, k)): ApiPath<(SessionId, u64)>,
) -> Result<Json<Value>, ApiError> {
    let part = SeqJsonPart::Package(usize::try_from(k).unwrap_or(usize::MAX));
    state
        .sessions
        .seqjson(id, part)
        .await?
        .map(Json)
        .ok_or_else(|| ApiError::NotFound(format!("the accepted commands have no package {k}")))
}

/// The whole day's commands as one SeqJSON sequence (`{name}-day`), with the packages and
/// the signed hashes in the metadata.
#[utoipa::path(get, path = "/api/v1/sessions/{id}/uplink/day.seq.json", operation_id = "get_day_seqjson", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id")),
    responses(
        (status = 200, description = "The day as SeqJSON (seq-json-schema 1.3)", body = Object, content_type = "application/json"),
        (status = 400, description = "Not a UUID (code invalid_id)", body = Problem),
        (status = 404, description = "No such session", body = Problem),
        (status = 409, description = "Not accepted (code not_accepted)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn day_seqjson(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<SessionId>,
) -> Result<Json<Value>, ApiError> {
    let day = state.sessions.seqjson(id, SeqJsonPart::Day).await?;
    day.map(Json)
        .ok_or_else(|| ApiError::Internal("the day's sequence is missing".into()))
}
