//! `GET /api/v1/sessions/{id}/iterations/{n}/margins?samples=&seed=&spread=`: the
//! Monte-Carlo margins of an iteration's fine plan ([`hpom::margins`]; what `hpom margins`
//! prints as JSON), computed off the request path on the blocking pool.

use crate::error::{ApiError, Problem};
use crate::extract::{ApiPath, ApiQuery};
use crate::state::AppState;
use axum::Json;
use axum::extract::State;
use hpom::margins::{Margins, MarginsOptions};
use hpom::solve::FinePlan;
use serde::{Deserialize, Serialize};
use store::SessionId;
use utoipa::{IntoParams, ToSchema};

/// Most samples one request may ask for.
pub const MAX_SAMPLES: u32 = 100_000;
/// Largest spread scale one request may ask for.
pub const MAX_SPREAD: f64 = 10.0;

/// The query of the margins.
#[derive(Clone, Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct MarginsQuery {
    /// Number of samples, 1 to 100000 (default 10000).
    #[param(minimum = 1, maximum = 100000)]
    pub samples: Option<u32>,
    /// Seed of the PRNG (ChaCha8), 0 to 2^63 - 1, default 1: one seed gives one result.
    /// (The document's integers are 64-bit signed, so the seed's range is theirs.)
    #[param(minimum = 0, maximum = 9223372036854775807_i64)]
    pub seed: Option<u64>,
    /// Scales every instruction's spread, 0 to 10 (default 1; 0: none).
    #[param(minimum = 0, maximum = 10)]
    pub spread: Option<f64>,
}

/// Percentiles of a behavior's slack, seconds.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct SlackQuantiles {
    /// 5th percentile.
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
}

/// One behavior's margins.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct BehaviorMargins {
    /// Instance id (as in the timeline).
    pub id: String,
    /// Behavior kind.
    pub behavior: String,
    /// Probability that it ends after its window's end (the loss of signal), or, unbound but
    /// needing the link, does not lie inside one window.
    pub p_window_miss: f64,
    /// Probability that the charge falls below the floor during it.
    pub p_energy_floor: f64,
    /// Seconds to its window's end (bound or link-needing behaviors) or to the next
    /// behavior's planned start; null when there is neither.
    pub slack_s: Option<SlackQuantiles>,
}

/// The margins of a fine plan (the schema of [`Margins`]).
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct MarginsBody {
    /// Samples drawn.
    pub samples: u32,
    /// The seed.
    pub seed: u64,
    /// The spread scale.
    pub spread: f64,
    /// Probability that no behavior misses its window or hits the floor.
    pub p_success: f64,
    /// Per behavior, in plan order.
    pub behaviors: Vec<BehaviorMargins>,
}

impl MarginsQuery {
    /// The options, refusing values out of range (422 naming the parameter).
    pub fn options(&self) -> Result<MarginsOptions, ApiError> {
        let samples = self.samples.unwrap_or(10_000);
        if !(1..=MAX_SAMPLES).contains(&samples) {
            return Err(ApiError::invalid_field(
                "invalid_query",
                "samples",
                format!("must be from 1 to {MAX_SAMPLES}, found {samples}"),
            ));
        }
        let spread = self.spread.unwrap_or(1.0);
        if !(spread.is_finite() && (0.0..=MAX_SPREAD).contains(&spread)) {
            return Err(ApiError::invalid_field(
                "invalid_query",
                "spread",
                format!("must be from 0 to {MAX_SPREAD}, found {spread}"),
            ));
        }
        let seed = self.seed.unwrap_or(1);
        if i64::try_from(seed).is_err() {
            return Err(ApiError::invalid_field(
                "invalid_query",
                "seed",
                format!("must be from 0 to {}, found {seed}", i64::MAX),
            ));
        }
        Ok(MarginsOptions {
            samples,
            seed,
            spread,
        })
    }
}

/// The Monte-Carlo margins of the iteration's fine plan executed as scheduled: per behavior
/// the probability of missing its window and of hitting the energy floor and its slack's
/// percentiles, and `p_success`, the probability that none of this happens anywhere. Each
/// instruction's duration and energy vary around their computed values by the library's
/// spreads (`uncertainty`, default from `tolerances`) times `spread`; deterministic for one
/// `seed`; `spread=0` gives `p_success` 1 for an accepted plan. 404 when the iteration has no
/// fine plan.
#[utoipa::path(get, path = "/api/v1/sessions/{id}/iterations/{n}/margins", operation_id = "get_margins", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id"), ("n" = i64, Path, minimum = 1, description = "The iteration, from 1"), MarginsQuery),
    responses(
        (status = 200, description = "The fine plan's margins", body = MarginsBody),
        (status = 404, description = "No such session or iteration, or the iteration has no fine plan", body = Problem),
        (status = 422, description = "A parameter out of range", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn get(
    State(state): State<AppState>,
    ApiPath((id, n)): ApiPath<(SessionId, i64)>,
    ApiQuery(q): ApiQuery<MarginsQuery>,
) -> Result<Json<Margins>, ApiError> {
    let options = q.options()?;
    let it = state.store.get_iteration(id, n).await?;
    let stored = state.store.get_session_summary(id).await?;
    let (loaded, _) = state.sessions.jobs.by_id(&state.store, stored.job).await?;
    let fine: FinePlan = it
        .artifacts
        .fine_plan
        .as_ref()
        .map(store::JsonText::read)
        .transpose()
        .map_err(|e| ApiError::Internal(format!("a stored fine plan does not read: {e}")))?
        .ok_or_else(|| ApiError::NotFound(format!("iteration {n} has no fine plan")))?;
    let m = tokio::task::spawn_blocking(move || {
        let hjob = hpom::expand::job_of(&loaded.compiled.library, &loaded.scenario);
        hpom::margins::margins(&loaded.compiled.library, &hjob, &fine, &options)
    })
    .await
    .map_err(|e| ApiError::Internal(format!("the margins task failed: {e}")))?
    .map_err(|e| ApiError::invalid_field("invalid_query", "samples", e.to_string()))?;
    Ok(Json(m))
}
