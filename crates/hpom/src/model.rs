//! The HPOM domain library: the four layers of SPEC §2 as a versioned JSON document.
//!
//! Top down: [`Operation`]s (one goal, several [`OperationOption`]s, each a combination of
//! behaviors with parameters and branch-point bindings), [`Behavior`]s (parameters, the one
//! default [`InstructionSequence`], rover-state preconditions and effects, temporal and
//! resource [`Constraints`]), instruction sequences (instructions, sub-sequences and
//! [`BranchPoint`]s) and [`VirtualInstruction`]s (a parameter table whose every value is
//! computed by a [`ValueSource`]). The document also carries the rover's power and drive
//! model and the consistency tolerances, which belong to the rover type, not to one job.
//!
//! The types are what a library file *says*; [`crate::check`] validates a library as a whole
//! (every reference resolves, no cycles, branch variables bound and typed) and reports every
//! fault with a JSON pointer.

use crate::value::ParamType;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The `format` every library declares.
pub const LIBRARY_FORMAT: &str = "hpom-library";
/// The library format version this crate reads and writes.
pub const LIBRARY_VERSION: u32 = 1;

/// A domain library (SPEC §2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(
    title = "HPOM domain library",
    description = "The four layers of the hierarchical plan object model (operations, behaviors, instruction sequences, virtual instructions) plus the rover's power and drive model and the consistency tolerances."
)]
pub struct Library {
    /// Always `hpom-library`.
    pub format: String,
    /// Format version; this crate reads version 1.
    pub version: u32,
    /// The library's name (becomes the PDDL domain name).
    pub name: String,
    /// Free text for operators.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// The rover's power and drive model, used by the built-in procedures.
    pub rover: RoverModel,
    /// Tolerances of the fine-versus-coarse comparison (stage 7).
    #[serde(default)]
    pub tolerances: Tolerances,
    /// Layer 4: parameterised virtual instructions.
    pub instructions: Vec<VirtualInstruction>,
    /// Layer 3: multi-branch instruction sequences.
    pub sequences: Vec<InstructionSequence>,
    /// Layer 2: constrained behaviors.
    pub behaviors: Vec<Behavior>,
    /// Layer 1: multi-option operations.
    pub operations: Vec<Operation>,
    /// The command dictionary: how each commanded instruction is encoded for uplink, and
    /// how commands are packaged ([`crate::commanding`]). Absent: every instruction is a
    /// row of `commands.csv` with its raw parameters, and nothing is packaged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dictionary: Option<CommandDictionary>,
}

impl Library {
    /// The instruction named `name`.
    pub fn instruction(&self, name: &str) -> Option<&VirtualInstruction> {
        self.instructions.iter().find(|i| i.name == name)
    }

    /// The sequence named `name`.
    pub fn sequence(&self, name: &str) -> Option<&InstructionSequence> {
        self.sequences.iter().find(|s| s.name == name)
    }

    /// The behavior named `name`.
    pub fn behavior(&self, name: &str) -> Option<&Behavior> {
        self.behaviors.iter().find(|b| b.name == name)
    }

    /// The operation named `name`.
    pub fn operation(&self, name: &str) -> Option<&Operation> {
        self.operations.iter().find(|o| o.name == name)
    }
}

/// What a virtual instruction stands for (SPEC §2 layer 4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum InstructionKind {
    /// A real rover command whose parameters are computed.
    Command,
    /// A time placeholder (an active delay).
    Delay,
    /// A computation request to a sub-planner.
    Computation,
}

/// Layer 4: a parameterised virtual instruction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VirtualInstruction {
    /// Unique name.
    pub name: String,
    /// Command, delay or computation.
    pub kind: InstructionKind,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// The parameter table, computed in order (a later parameter may read an earlier one).
    #[serde(default)]
    pub params: Vec<InstructionParam>,
    /// How long the instruction takes, in seconds (may read the parameters).
    pub duration: ValueSource,
    /// Net energy change in percent of the battery (negative: consumed); may read the
    /// parameters and `duration`. Absent: zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy: Option<ValueSource>,
    /// Rover state the instruction changes when it ends, each an expression over its
    /// parameters (e.g. `heading` from a drive's final heading).
    #[serde(default, skip_serializing_if = "StateSets::is_empty")]
    pub sets: StateSets,
    /// How much the real duration and energy draw may differ from the computed ones, for
    /// the Monte-Carlo margins ([`crate::margins`]). Absent, or a spread absent from it:
    /// the library's default from its `tolerances`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<Uncertainty>,
}

/// The relative spread of an instruction's real duration and energy around the computed
/// values: the real value is the computed one times a multiplier on `[1 − s, 1 + s]`
/// (triangular, see [`crate::margins`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Uncertainty {
    /// Relative spread of the duration, 0 to 1 (default: `tolerances.duration_rel`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = 0.0, max = 1.0))]
    pub duration_rel: Option<f64>,
    /// Relative spread of the energy change, 0 to 1 (default: `tolerances.numeric_rel`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = 0.0, max = 1.0))]
    pub energy_rel: Option<f64>,
}

/// State changes at the end of an instruction.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StateSets {
    /// New rover position (waypoint name or point).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<String>,
    /// New heading, degrees from north through east.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading: Option<String>,
    /// New work mode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub work_mode: Option<String>,
}

impl StateSets {
    /// Whether nothing is set.
    pub fn is_empty(&self) -> bool {
        self.position.is_none() && self.heading.is_none() && self.work_mode.is_none()
    }
}

/// One row of an instruction's parameter table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InstructionParam {
    /// Parameter name.
    pub name: String,
    /// Its type.
    #[serde(rename = "type")]
    pub ty: ParamType,
    /// Unit, for people (`deg`, `s`, `Mbit`, ...).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// An enum's members.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub values: Vec<String>,
    /// How the value is obtained.
    pub value: ValueSource,
    /// Largest fine-versus-coarse difference that is still consistent (overrides the
    /// library's default for the type).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
}

/// How a value is obtained: a constant, an expression, or a procedure call. Static values
/// are computed once, in the coarse plan; dynamic ones are recomputed whenever the timing of
/// the layers above changes (in the fine plan of every iteration).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum ValueSource {
    /// A number (static).
    Number(f64),
    /// An expression (static), e.g. `"volume_mbit * 1000 / rate_kbps"`.
    Text(String),
    /// `{"const": v, "dynamic": false}`.
    Const(ConstSource),
    /// `{"expr": "...", "dynamic": false}`.
    Expr(ExprSource),
    /// `{"procedure": "path_planner", "inputs": {"to": "to"}, "output": "duration"}`.
    Procedure(ProcedureSource),
}

impl ValueSource {
    /// Whether the value is recomputed when timing changes.
    pub fn is_dynamic(&self) -> bool {
        match self {
            ValueSource::Number(_) | ValueSource::Text(_) => false,
            ValueSource::Const(c) => c.dynamic,
            ValueSource::Expr(e) => e.dynamic,
            ValueSource::Procedure(p) => p.dynamic,
        }
    }
}

/// A constant value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ConstSource {
    /// The value.
    #[serde(rename = "const")]
    pub value: serde_json::Value,
    /// Recomputed when timing changes (meaningless for a constant; allowed for symmetry).
    #[serde(default)]
    pub dynamic: bool,
}

/// An expression over behavior parameters, branch variables, item arguments, earlier
/// parameters and the rover state (`energy`, `heading`, `time`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ExprSource {
    /// The expression ([`crate::expr`]).
    pub expr: String,
    /// Recomputed when timing changes.
    #[serde(default)]
    pub dynamic: bool,
}

/// A call of an external computation procedure (a sub-planner).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProcedureSource {
    /// The procedure's name in the registry.
    pub procedure: String,
    /// Named inputs, each an expression.
    #[serde(default)]
    pub inputs: BTreeMap<String, String>,
    /// Which of the procedure's outputs is the value.
    pub output: String,
    /// Recomputed when timing changes (default: yes, procedures read the rover state).
    #[serde(default = "yes")]
    pub dynamic: bool,
}

fn yes() -> bool {
    true
}

/// Layer 3: a multi-branch instruction sequence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InstructionSequence {
    /// Unique name.
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// The items, in order.
    pub items: Vec<SequenceItem>,
}

/// One item of a sequence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum SequenceItem {
    /// A virtual instruction.
    Instruction(InstructionItem),
    /// A sub-sequence (a macro: sequences nest).
    Sequence(SubSequenceItem),
    /// A branch point.
    Branch(BranchItem),
}

/// `{"instruction": "trial_photo", "args": {"mode": "'trial'"}}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InstructionItem {
    /// The instruction's name.
    pub instruction: String,
    /// Extra names visible to the instruction's sources, each an expression.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub args: BTreeMap<String, String>,
}

/// `{"sequence": "formal_photos", "args": {...}}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SubSequenceItem {
    /// The sub-sequence's name.
    pub sequence: String,
    /// Extra names visible inside it, each an expression.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub args: BTreeMap<String, String>,
}

/// `{"branch": {...}}`: a branch point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BranchItem {
    /// The branch point.
    pub branch: BranchPoint,
}

/// A branch point: expands the sequence by pattern (SPEC §2 layer 3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BranchPoint {
    /// The branch variable's name; options bind it by this name.
    pub name: String,
    /// What kind of branch point.
    pub kind: BranchKind,
    /// The variable's type: `int` for repeat, `bool` for optional, `enum` (or `string`,
    /// `bool`, `int`) for choice.
    #[serde(rename = "type")]
    pub ty: ParamType,
    /// The value when no option binds it.
    pub default: serde_json::Value,
    /// An enum's members (for a choice: the variant names).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub values: Vec<String>,
    /// Repeat and optional: the items repeated or included.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub items: Vec<SequenceItem>,
    /// Choice: the items of each variant, by value.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub variants: BTreeMap<String, Vec<SequenceItem>>,
}

/// The kinds of branch point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BranchKind {
    /// Repeat `items` N times (N from the variable, an int ≥ 0).
    Repeat,
    /// Choose the variant named by the variable's value.
    Choice,
    /// Include `items` if the variable is true.
    Optional,
}

/// A named, typed parameter with an optional default (behaviors and operations).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ParamDecl {
    /// Name.
    pub name: String,
    /// Type.
    #[serde(rename = "type")]
    pub ty: ParamType,
    /// Unit, for people.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// An enum's members.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub values: Vec<String>,
    /// Value when none is given; without one the parameter is required.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub default: Option<serde_json::Value>,
}

/// Layer 2: a constrained behavior.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Behavior {
    /// Unique name (the behavior kind: `perceive`, `blind_move`, ...).
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Parameters.
    #[serde(default)]
    pub params: Vec<ParamDecl>,
    /// The one default instruction sequence.
    pub sequence: String,
    /// Rover state required at the start.
    #[serde(default)]
    pub preconditions: StatePreconditions,
    /// Rover state at the end.
    #[serde(default)]
    pub effects: StateEffects,
    /// Temporal and resource constraints.
    #[serde(default)]
    pub constraints: Constraints,
    /// The planner may insert it by itself, any number of times (charge, wait).
    #[serde(default)]
    pub insertable: bool,
    /// An insertable behavior whose numeric parameter the planner chooses (a charge's
    /// `target`): sized to what the day needs instead of always the default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sized: Option<Sizing>,
    /// A note for the plan table, an expression over parameters and the values computed
    /// (`"site + ' sun ' + sun_azimuth"`); its instructions' parameters are in scope.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// How the planner sizes an insertable behavior: it chooses `param` among the levels the
/// day's behaviors need at their starts (each need plus `margin`, up to the parameter's
/// default, which is always a level), one PDDL action per level.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Sizing {
    /// The numeric parameter chosen (a charge's `target`, percent).
    pub param: String,
    /// Added to each need, in the parameter's unit (percentage points for a charge).
    #[serde(default)]
    pub margin: f64,
    /// Most levels, the default included (the lowest needs are dropped first).
    #[serde(default = "default_levels")]
    pub levels: usize,
}

fn default_levels() -> usize {
    4
}

/// Rover state a behavior needs at its start.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StatePreconditions {
    /// The rover must stand here (expression giving a waypoint name) throughout.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<String>,
    /// The rover must be in one of these work modes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub work_mode: Vec<String>,
}

/// Rover state after a behavior.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StateEffects {
    /// Where the rover ends (expression giving a waypoint name).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<String>,
    /// The work mode it ends in.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub work_mode: Option<String>,
}

/// Temporal and resource constraints of a behavior. Expressions may read the behavior's
/// parameters, `duration` (its computed duration) and the job functions `window_start(i)`
/// and `window_end(i)`; times are seconds from the plan's origin. A window's end is the
/// instant the link is lost: work that needs it ends at or before that instant.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Constraints {
    /// Needs the communication link over all of its duration.
    #[serde(default)]
    pub comm_window: bool,
    /// Not to start before this time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub release: Option<String>,
    /// To end by this time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deadline: Option<String>,
    /// Least acceptable duration, seconds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_duration: Option<String>,
    /// Greatest acceptable duration, seconds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_duration: Option<String>,
    /// Must come after the nearest earlier behavior of each of these kinds.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub after: Vec<String>,
    /// Must come before the nearest later behavior of each of these kinds.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub before: Vec<String>,
    /// Battery charge (percent) needed at the start.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_energy_at_start: Option<String>,
    /// Binds the instance to one communication window: an expression giving the window's
    /// index (0-based, in the job's forecast). A bound behavior starts at or after the
    /// window's start, ends at or before its end, and holds the link over all of it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<String>,
    /// Makes the behavior one side of a TT&C bracket of its `window`: `open` (entering the
    /// TT&C zone) or `close` (leaving it). Every behavior the operator places between the
    /// `open` of window k and the `close` of window k (or the next `open`) is bound to
    /// window k.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bracket: Option<Bracket>,
}

/// Which side of a TT&C bracket a behavior is (see [`Constraints::bracket`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Bracket {
    /// Opens the bracket: the work after it belongs to its window.
    Open,
    /// Closes the bracket: the work before it (back to the open) belongs to its window.
    Close,
}

/// Layer 1: a multi-option operation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Operation {
    /// Unique name.
    pub name: String,
    /// The one clear goal, in words.
    pub goal: String,
    /// Parameters given when the operation is planned (e.g. the site).
    #[serde(default)]
    pub params: Vec<ParamDecl>,
    /// The options.
    pub options: Vec<OperationOption>,
    /// The option taken when the operator chooses none.
    pub default_option: String,
    /// Behavior kinds in their default order; behaviors of an option are sorted by it
    /// (stably; kinds not listed keep their place at the end). Empty: the option's order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub default_order: Vec<String>,
}

/// One option of an operation: a combination of behaviors with their parameters, and the
/// settings of every matching branch point in those behaviors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OperationOption {
    /// Name, unique within the operation.
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// The behaviors, with parameters as expressions over the operation's parameters.
    pub behaviors: Vec<OptionBehavior>,
    /// Branch-point settings: `name` sets that branch point in every behavior of the option
    /// that has it; `behavior.name` sets it in that behavior only.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub bindings: BTreeMap<String, serde_json::Value>,
}

/// A behavior of an option.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OptionBehavior {
    /// The behavior kind.
    pub behavior: String,
    /// Parameters, each an expression over the operation's parameters.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub params: BTreeMap<String, String>,
}

/// The rover model the built-in procedures use.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RoverModel {
    /// Battery capacity, watt-hours (100 % of charge).
    pub battery_wh: f64,
    /// Charge (percent) never to be gone below.
    pub energy_floor: f64,
    /// Charge (percent) of a full battery; computed energy is capped here.
    #[serde(default = "hundred")]
    pub energy_max: f64,
    /// The solar wings.
    pub wings: Vec<Wing>,
    /// Consumption per work mode, watts.
    pub modes: BTreeMap<String, f64>,
    /// The work mode between behaviors (its consumption applies while the rover waits).
    #[serde(default = "idle_mode")]
    pub idle_mode: String,
    /// Driving.
    pub drive: DriveModel,
    /// Ground-to-rover uplink rate, bits per second, where the scenario's window gives
    /// none (`forecasts.communication[k].uplink_bps`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uplink_bps: Option<f64>,
}

fn idle_mode() -> String {
    "idle".into()
}

fn hundred() -> f64 {
    100.0
}

/// A flat solar wing fixed to the rover body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Wing {
    /// Name, for reports.
    pub name: String,
    /// Cell area, m².
    pub area_m2: f64,
    /// Conversion efficiency, 0..1.
    pub efficiency: f64,
    /// Tilt of the wing's normal from the rover's up axis, degrees.
    pub tilt_deg: f64,
    /// Direction the normal leans to, degrees clockwise from the rover's forward axis
    /// (90: right side, 270: left side).
    pub azimuth_deg: f64,
}

/// Driving figures for the path planner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DriveModel {
    /// Speed on flat ground, m/s.
    pub speed_m_s: f64,
    /// Turning rate in place, degrees per second.
    pub turn_rate_deg_s: f64,
    /// Steepest traversable slope, degrees (grid and DEM maps).
    #[serde(default = "twenty")]
    pub max_slope_deg: f64,
    /// Largest elevation step between neighbouring DEM cells, metres.
    #[serde(default = "max_step")]
    pub max_step_m: f64,
    /// Radius of the rover's footprint, metres: slope and roughness are taken over it, and
    /// hazards and unknown ground are kept this far away (DEM maps).
    #[serde(default = "footprint")]
    pub footprint_radius_m: f64,
    /// Roughest traversable ground (RMS residual of the footprint's plane), metres; none:
    /// no limit (DEM maps).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_roughness_m: Option<f64>,
    /// Work mode while driving (its consumption applies).
    #[serde(default = "drive_mode")]
    pub mode: String,
}

fn twenty() -> f64 {
    20.0
}

fn max_step() -> f64 {
    0.2
}

fn footprint() -> f64 {
    0.75
}

fn drive_mode() -> String {
    "drive".into()
}

/// Largest fine-versus-coarse differences that are still consistent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Tolerances {
    /// Durations: absolute part, seconds.
    #[serde(default = "one")]
    pub duration_s: f64,
    /// Durations: relative part (the tolerance is the larger of the two).
    #[serde(default = "rel")]
    pub duration_rel: f64,
    /// Energies, percentage points.
    #[serde(default = "half")]
    pub energy: f64,
    /// Angles, degrees.
    #[serde(default = "half")]
    pub angle_deg: f64,
    /// Other numbers, relative.
    #[serde(default = "rel")]
    pub numeric_rel: f64,
    /// How far the rover's reported state may be from the fine plan's prediction before
    /// the rest of the day is planned again (telemetry reconciliation).
    #[serde(default)]
    pub telemetry: TelemetryTolerances,
}

/// Largest differences between a telemetry report and the fine plan's prediction that
/// leave the plan standing ([`crate::execution::reconcile`]). Beyond any of them the
/// remaining behaviors are planned again from the reported state.
///
/// They are wider than the fine-versus-coarse tolerances on purpose: those compare two
/// computations of the same model, these compare the model with the Moon.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TelemetryTolerances {
    /// Battery charge, percentage points (default 5).
    #[serde(default = "five")]
    pub energy: f64,
    /// Position, metres (default 0.5: a tenth of a CE-4 traverse leg).
    #[serde(default = "half")]
    pub position_m: f64,
    /// Time, seconds: how far a completed behavior's end (or the schedule) may be from the
    /// plan (default 300).
    #[serde(default = "five_minutes")]
    pub time_s: f64,
    /// Heading, degrees, when the report gives one (default 5).
    #[serde(default = "five")]
    pub heading_deg: f64,
}

fn five() -> f64 {
    5.0
}
fn five_minutes() -> f64 {
    300.0
}

impl Default for TelemetryTolerances {
    fn default() -> Self {
        TelemetryTolerances {
            energy: five(),
            position_m: half(),
            time_s: five_minutes(),
            heading_deg: five(),
        }
    }
}

fn one() -> f64 {
    1.0
}
fn rel() -> f64 {
    0.01
}
fn half() -> f64 {
    0.5
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            duration_s: one(),
            duration_rel: rel(),
            energy: half(),
            angle_deg: half(),
            numeric_rel: rel(),
            telemetry: TelemetryTolerances::default(),
        }
    }
}

/// The command dictionary of a rover type: for each commanded virtual instruction its stem
/// and typed arguments, and the figures of uplink packaging (docs/design/commanding.md).
///
/// An instruction is *commanded* when its kind is `command` and it is not listed in
/// `ground_only`; a `delay` or `computation` never is. A commanded instruction without an
/// entry is a stage-7 finding wherever a plan uses it (not a library fault).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CommandDictionary {
    /// Free text (where the figures come from).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Instructions of kind `command` carried out by the ground (or a relay), producing no
    /// rover command.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ground_only: Vec<String>,
    /// Bytes every uplink package adds to its commands (file header, checksum, framing).
    #[serde(default)]
    #[schemars(range(min = 0))]
    pub package_overhead_bytes: u64,
    /// Largest package, bytes with the overhead (absent: no limit but the window's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = 1))]
    pub max_package_bytes: Option<u64>,
    /// Seconds a package must be on board before its first command executes.
    #[serde(default)]
    #[schemars(range(min = 0.0))]
    pub lead_s: f64,
    /// The commands, one per commanded instruction.
    pub commands: Vec<CommandDef>,
}

impl CommandDictionary {
    /// The entry of instruction `name`.
    pub fn command(&self, name: &str) -> Option<&CommandDef> {
        self.commands.iter().find(|c| c.instruction == name)
    }
}

/// One command of the dictionary: the stem a virtual instruction is uplinked as.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CommandDef {
    /// The virtual instruction (of kind `command`).
    pub instruction: String,
    /// The command's stem in the flight dictionary (`YT2_DRV_MOVE`).
    pub stem: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Fixed size of the encoded command (opcode, time tag, length), bytes.
    pub bytes: u64,
    /// The arguments in encoding order, each one of the instruction's parameters.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub args: Vec<ArgDef>,
}

impl CommandDef {
    /// The encoded size: the fixed part plus every argument.
    pub fn size(&self) -> u64 {
        self.args
            .iter()
            .fold(self.bytes, |n, a| n.saturating_add(a.bytes))
    }
}

/// The type of a command argument.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ArgType {
    /// A real number, rounded to `decimals`.
    Float,
    /// A whole number.
    Integer,
    /// One of `values`, sent by name (encoded as its index).
    Enum,
    /// `true` or `false`.
    Boolean,
    /// Text of at most `width` characters.
    String,
}

/// One argument of a command.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ArgDef {
    /// The instruction parameter it carries.
    pub name: String,
    /// Its type on board.
    #[serde(rename = "type")]
    pub ty: ArgType,
    /// Unit, for people.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// Float and integer: `[min, max]`, both included.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<[f64; 2]>,
    /// Enum: the members, in encoding order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub values: Vec<String>,
    /// Float: decimal places it is encoded with (default 3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(range(max = 9))]
    pub decimals: Option<u32>,
    /// String: most characters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<u32>,
    /// Encoded size, bytes.
    pub bytes: u64,
}

/// Most decimal places a float argument may take.
pub const MAX_DECIMALS: u32 = 9;
/// Decimal places of a float argument that states none.
pub const DEFAULT_DECIMALS: u32 = 3;
