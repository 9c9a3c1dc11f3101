//! The findings that stage 7 reports: one [`ReportItem`] per difference or broken
//! constraint, with its [`Severity`]. Their own module, so that the consistency analysis and
//! the audits that feed it ([`crate::audit`]) both depend on it and not on each other.

use crate::value::Value;
use serde::{Deserialize, Serialize};

/// How serious a finding is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Severity {
    /// For information.
    Info,
    /// Beyond tolerance; re-planning with the fine value resolves it.
    Warning,
    /// A constraint the fine plan breaks.
    Error,
}

/// One finding of the analysis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReportItem {
    /// How serious.
    pub severity: Severity,
    /// The behavior instance.
    pub behavior_id: String,
    /// Its kind.
    pub behavior: String,
    /// The instruction, by name, if the finding is about one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instruction: Option<String>,
    /// Its position in the behavior's flat instruction list.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instruction_index: Option<usize>,
    /// `duration`, `energy`, a parameter's name, or the constraint (`window`, `overlap`,
    /// `energy_floor`, `energy_threshold`, `release`, `deadline`, `min_duration`,
    /// `max_duration`).
    pub field: String,
    /// The coarse value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coarse: Option<Value>,
    /// The fine value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fine: Option<Value>,
    /// Fine minus coarse, for numbers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delta: Option<f64>,
    /// The tolerance applied.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// What was found.
    pub message: String,
    /// What to do, in operator terms.
    pub suggestion: String,
    /// Whether re-planning with the fine values can resolve it.
    pub fixable: bool,
}
