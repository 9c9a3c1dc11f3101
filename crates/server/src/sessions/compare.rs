//! Comparing options: every option of every operation that has more than one, each run
//! through the whole loop for the session's current operations, at a stage where the
//! operator chooses (operation planning, awaiting revision). The rows are stored with the
//! session at the revision they were computed at.

use super::SessionRunner;
use crate::fault::ServiceError;
use crate::limits::PlanLimits;
use hpom::Stage;
use hpom::compare::Row;
use serde::Serialize;
use serde_json::json;
use std::time::Duration;
use store::{SessionId, SessionStatus};

impl SessionRunner {
    /// Runs every option of session `id` (at `revision`) through the loop within the job's
    /// time limit per case, stores the rows (as `R`, the caller's shape of a row) with the
    /// session and returns them.
    pub async fn compare_options<R: From<Row> + Serialize>(
        &self,
        id: SessionId,
        revision: i64,
    ) -> Result<Vec<R>, ServiceError> {
        let (stored, machine) = self.at_revision(id, revision).await?;
        if !matches!(
            machine.stage,
            Stage::OperationPlanning | Stage::AwaitingRevision
        ) || stored.status == SessionStatus::Running
            || machine.running
        {
            return Err(ServiceError::Conflict {
                code: "compare_not_allowed",
                message: format!(
                    "options are compared at operation_planning or awaiting_revision, not at {} ({})",
                    machine.stage.name(),
                    stored.status
                ),
                details: json!({"stage": machine.stage.name(), "status": stored.status.as_str()}),
            });
        }
        let (loaded, job) = self.jobs.by_id(&self.store, stored.job).await?;
        let limits: PlanLimits = serde_json::from_value(job.limits.clone()).unwrap_or_default();
        let scenario = super::jobs::with_operations(&loaded.scenario, &machine);
        let limit = Duration::from_secs_f64(limits.timeout_seconds.clamp(0.001, 3600.0));
        let rows = crate::solver_thread::off_thread(move || {
            let registry = hpom::Registry::builtin();
            let cases = hpom::compare::cases(&loaded.compiled, &scenario).map_err(|e| {
                ServiceError::Invalid {
                    code: "invalid_operations",
                    message: format!("stage 1 refuses the session's operations: {e}"),
                    details: serde_json::Value::Null,
                }
            })?;
            let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
            Ok(crate::compare_runs::run_cases(
                &loaded.compiled,
                &registry,
                &cases,
                limit,
                threads,
            ))
        })
        .await?;
        let rows: Vec<R> = rows.into_iter().map(R::from).collect();
        let value = serde_json::to_value(&rows)
            .map_err(|e| ServiceError::Internal(format!("comparison rows to JSON: {e}")))?;
        self.store
            .add_comparison(id, stored.revision, &value)
            .await?;
        Ok(rows)
    }
}
