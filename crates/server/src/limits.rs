//! The limits of one solve (a planning run, or stage 6 of a session's job): time, memory,
//! which planner or portfolio, and their checks against the server's configuration.

use crate::fault::ServiceError;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Limits of one solve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PlanLimits {
    /// Wall-clock limit in seconds (default 10; at most the server's `--max-plan-seconds`).
    /// The best plan found by then is the result.
    #[serde(default = "default_timeout")]
    // The maximum is the server's `--max-plan-seconds`: `openapi::document` writes it.
    #[schema(default = 10.0, exclusive_minimum = 0.0)]
    pub timeout_seconds: f64,
    /// Stop at the first plan instead of improving it until the limit.
    #[serde(default)]
    pub first_only: bool,
    /// Memory for stored search states, in MiB (default 1024, from 16 to 16384).
    #[serde(
        default = "default_memory",
        deserialize_with = "crate::extract::integer"
    )]
    #[schema(default = 1024, minimum = 16, maximum = 16384)]
    pub memory_mib: u64,
    /// Plan with this planner: `hpom` (ours, the default) or an entry of the server's
    /// planners file (`hpom serve --planners`). An outside plan is used only if it
    /// validates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planner: Option<String>,
    /// Run these planners at once (`hpom` for ours) and keep the best validated plan; the
    /// result lists each one's outcome. Not with `planner`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub portfolio: Option<Vec<String>>,
}

fn default_timeout() -> f64 {
    10.0
}

fn default_memory() -> u64 {
    1024
}

impl Default for PlanLimits {
    fn default() -> Self {
        PlanLimits {
            timeout_seconds: default_timeout(),
            first_only: false,
            memory_mib: default_memory(),
            planner: None,
            portfolio: None,
        }
    }
}

impl PlanLimits {
    /// The planners to run: `planner`, or `portfolio`, or ours alone.
    pub fn planner_names(&self) -> Vec<String> {
        match (&self.planner, &self.portfolio) {
            (Some(p), _) => vec![p.clone()],
            (None, Some(list)) => list.clone(),
            (None, None) => vec![portfolio::OURS.to_string()],
        }
    }

    /// Checks `planner` and `portfolio` against the server's planners file.
    pub fn check_planners(
        &self,
        base: &str,
        planners: &portfolio::PlannersFile,
    ) -> Result<(), ServiceError> {
        let field = if self.planner.is_some() {
            "planner"
        } else {
            "portfolio"
        };
        let invalid = |message: String| {
            ServiceError::invalid_field("invalid_limits", format!("{base}/{field}"), message)
        };
        if self.planner.is_some() && self.portfolio.is_some() {
            return Err(invalid("give planner or portfolio, not both".into()));
        }
        let names = self.planner_names();
        if names.is_empty() {
            return Err(invalid("the portfolio is empty".into()));
        }
        for (i, n) in names.iter().enumerate() {
            if names[..i].contains(n) {
                return Err(invalid(format!("planner '{n}' is named twice")));
            }
        }
        planners
            .check_names(&names)
            .map_err(|e| invalid(e.to_string()))
    }

    /// Checks the ranges; the error names the field by its JSON pointer under `base`.
    pub fn check(&self, base: &str, max_seconds: f64) -> Result<(), ServiceError> {
        let t = self.timeout_seconds;
        if !(t.is_finite() && t > 0.0 && t <= max_seconds) {
            return Err(ServiceError::invalid_field(
                "invalid_limits",
                format!("{base}/timeout_seconds"),
                format!("must be more than 0 and at most {max_seconds} seconds, found {t}"),
            ));
        }
        if !(16..=16384).contains(&self.memory_mib) {
            return Err(ServiceError::invalid_field(
                "invalid_limits",
                format!("{base}/memory_mib"),
                format!("must be from 16 to 16384 MiB, found {}", self.memory_mib),
            ));
        }
        Ok(())
    }
}
