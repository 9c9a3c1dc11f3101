//! Commanding: a fine plan's virtual instructions as the rover's commands, encoded by the
//! library's [`CommandDictionary`].
//!
//! Contract: [`commanding`] says what an instruction becomes (a command of the dictionary,
//! ground-only, a command the dictionary lacks, or — without a dictionary — a raw row as
//! before); [`format_args()`] encodes a command's arguments (floats rounded to their decimal
//! places, enums by name) and never fails: a value that does not fit its argument is kept
//! as it is, and stage 7's [`audit_dictionary`] reports it as an error finding before the
//! plan can be accepted. The audit reads the fine plan and the dictionary itself and shares
//! no code with the formatter.
//!
//! Design: docs/design/commanding.md

use crate::expand::PlannedInstruction;
use crate::model::{ArgDef, ArgType, CommandDef, CommandDictionary, InstructionKind};
use crate::report::{ReportItem, Severity};
use crate::solve::FinePlan;
use crate::value::Value;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// What a virtual instruction becomes on the uplink.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Commanding<'a> {
    /// The library has no dictionary: a row with its raw parameters, not packaged.
    Raw,
    /// A command of the dictionary.
    Command(&'a CommandDef),
    /// A delay, a computation, or a command the dictionary lists as ground-only: no
    /// rover command.
    GroundOnly,
    /// A command the dictionary has no entry for (a stage-7 finding).
    Missing,
}

/// What instruction `name` of `kind` becomes under `dictionary`.
pub fn commanding<'a>(
    dictionary: Option<&'a CommandDictionary>,
    name: &str,
    kind: InstructionKind,
) -> Commanding<'a> {
    let Some(d) = dictionary else {
        return Commanding::Raw;
    };
    if kind != InstructionKind::Command || d.ground_only.iter().any(|g| g == name) {
        return Commanding::GroundOnly;
    }
    d.command(name)
        .map_or(Commanding::Missing, Commanding::Command)
}

/// One encoded argument of a command.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CommandArg {
    /// The argument (the instruction parameter it carries).
    pub name: String,
    /// Its type on board.
    #[serde(rename = "type")]
    pub ty: ArgType,
    /// The value as encoded (a float rounded to its decimal places, an enum's name).
    pub value: Value,
    /// The value as written in `commands.csv` (JSON, floats with exactly their decimal
    /// places): the bytes a sign-off hashes.
    pub text: String,
    /// Unit, for people.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
}

/// Encodes the arguments of `def` from an instruction's computed parameters, in the
/// dictionary's order. A missing parameter is encoded as JSON `null`; a value of the
/// wrong type is kept raw (stage 7 reports both).
pub fn format_args(def: &CommandDef, params: &BTreeMap<String, Value>) -> Vec<CommandArg> {
    def.args
        .iter()
        .map(|a| {
            let (value, text) = match params.get(&a.name) {
                Some(v) => encode(a, v),
                None => (Value::Str(String::new()), "null".to_string()),
            };
            CommandArg {
                name: a.name.clone(),
                ty: a.ty,
                value,
                text,
                unit: a.unit.clone(),
            }
        })
        .collect()
}

fn raw(v: &Value) -> (Value, String) {
    (
        v.clone(),
        serde_json::to_string(v).unwrap_or_else(|_| "null".into()),
    )
}

fn encode(a: &ArgDef, v: &Value) -> (Value, String) {
    match (a.ty, v) {
        (ArgType::Float, Value::Float(_) | Value::Int(_)) => {
            let x = v.as_f64().unwrap_or(0.0);
            if !x.is_finite() {
                return raw(v);
            }
            let d = a
                .decimals
                .unwrap_or(crate::model::DEFAULT_DECIMALS)
                .min(crate::model::MAX_DECIMALS);
            let scale = 10f64.powi(d as i32);
            let mut r = (x * scale).round() / scale;
            if r == 0.0 {
                r = 0.0; // no "-0.00"
            }
            (Value::Float(r), format!("{r:.prec$}", prec = d as usize))
        }
        (ArgType::Integer, Value::Int(i)) => (Value::Int(*i), i.to_string()),
        (ArgType::Integer, Value::Float(f)) if f.fract() == 0.0 && f.abs() < 9.0e15 => {
            let i = *f as i64;
            (Value::Int(i), i.to_string())
        }
        (ArgType::Boolean, Value::Bool(b)) => (Value::Bool(*b), b.to_string()),
        (ArgType::Enum | ArgType::String, Value::Str(_)) => raw(v),
        _ => raw(v),
    }
}

/// The arguments as the JSON object `commands.csv` writes in its `params` column, in the
/// dictionary's order.
pub fn args_json(args: &[CommandArg]) -> String {
    let fields: Vec<String> = args
        .iter()
        .map(|a| {
            format!(
                "{}:{}",
                serde_json::to_string(&a.name).unwrap_or_default(),
                a.text
            )
        })
        .collect();
    format!("{{{}}}", fields.join(","))
}

/// Stage 7's dictionary check of a fine plan: every instruction the rover is to execute
/// (behaviors not done) that is a command must have a dictionary entry, and each of its
/// arguments must be of its type and, encoded, inside its range. Each fault is an error
/// finding naming the behavior, the instruction and the argument, with the value and
/// what the dictionary allows; re-planning cannot fix it (`fixable: false`).
///
/// Written apart from [`format_args()`] and [`commanding`]: it reads the dictionary and the
/// fine plan itself.
pub fn audit_dictionary(dictionary: &CommandDictionary, fine: &FinePlan) -> Vec<ReportItem> {
    let mut items = Vec::new();
    for fb in &fine.behaviors {
        let b = &fb.planned;
        if b.executed {
            continue;
        }
        for (k, ins) in b.instructions.iter().enumerate() {
            if ins.kind != InstructionKind::Command || dictionary.ground_only.contains(&ins.name) {
                continue;
            }
            let finding =
                |field: &str, fine: Option<Value>, message: String, suggestion: String| {
                    ReportItem {
                        severity: Severity::Error,
                        behavior_id: b.id.clone(),
                        behavior: b.behavior.clone(),
                        instruction: Some(ins.name.clone()),
                        instruction_index: Some(k),
                        field: field.to_string(),
                        coarse: None,
                        fine,
                        delta: None,
                        tolerance: None,
                        message,
                        suggestion,
                        fixable: false,
                    }
                };
            let Some(def) = dictionary
                .commands
                .iter()
                .find(|c| c.instruction == ins.name)
            else {
                items.push(finding(
                    "command",
                    None,
                    format!(
                        "{} '{}': instruction '{}' is a command, but the command dictionary has no entry for it",
                        b.id, b.behavior, ins.name
                    ),
                    format!(
                        "add a command for '{}' to the library's dictionary, or list it in dictionary.ground_only if the ground carries it out",
                        ins.name
                    ),
                ));
                continue;
            };
            for a in &def.args {
                if let Some((value, message)) = argument_fault(a, ins) {
                    items.push(finding(
                        &a.name,
                        value,
                        format!(
                            "{} '{}': argument '{}' of instruction '{}' (command {}) {message}",
                            b.id, b.behavior, a.name, ins.name, def.stem
                        ),
                        "revise the operation's parameters or option so that the value fits, or correct the dictionary".into(),
                    ));
                }
            }
        }
    }
    items
}

/// Why an argument's computed value does not fit it, if it does not.
fn argument_fault(a: &ArgDef, ins: &PlannedInstruction) -> Option<(Option<Value>, String)> {
    let Some(v) = ins.params.get(&a.name) else {
        return Some((None, "has no computed value".into()));
    };
    let fault = |m: String| Some((Some(v.clone()), m));
    let number = match v {
        Value::Int(i) => Some(*i as f64),
        Value::Float(f) => Some(*f),
        _ => None,
    };
    match a.ty {
        ArgType::Float | ArgType::Integer => {
            let Some(x) = number.filter(|x| x.is_finite()) else {
                return fault(format!("is {v}, not a finite number"));
            };
            let sent = if a.ty == ArgType::Integer {
                if x != x.trunc() {
                    return fault(format!("is {x}, not a whole number"));
                }
                x
            } else {
                let places = a.decimals.unwrap_or(3).min(9) as i32;
                let p = 10f64.powi(places);
                (x * p).round() / p
            };
            if let Some([lo, hi]) = a.range
                && !(lo <= sent && sent <= hi)
            {
                return fault(format!(
                    "is {sent}{}, outside its range [{lo}, {hi}]",
                    a.unit
                        .as_deref()
                        .map(|u| format!(" {u}"))
                        .unwrap_or_default()
                ));
            }
            None
        }
        ArgType::Boolean => match v {
            Value::Bool(_) => None,
            _ => fault(format!("is {v}, not a boolean")),
        },
        ArgType::Enum => match v {
            Value::Str(s) if a.values.contains(s) => None,
            Value::Str(s) => fault(format!(
                "is '{s}', not one of its values ({})",
                a.values.join(", ")
            )),
            _ => fault(format!("is {v}, not an enum name")),
        },
        ArgType::String => match v {
            Value::Str(s) => match a.width {
                Some(w) if s.chars().count() > w as usize => {
                    fault(format!("is '{s}', longer than its width of {w} characters"))
                }
                _ => None,
            },
            _ => fault(format!("is {v}, not text")),
        },
    }
}

/// Stage 7's uplink check of a fine plan (with a dictionary): its commands packed
/// ([`crate::uplink::pack`]), every command that cannot be sent in time an error finding
/// with a suggestion, and the packing re-checked by [`crate::uplink::verify`] (a rule it
/// breaks is a fault of hpom, reported as an error all the same). Nothing is sent before
/// `not_before`, the time of the telemetry report the plan starts from.
pub fn audit_uplink(
    job: &crate::procedure::Job,
    fine: &FinePlan,
    not_before: f64,
) -> Vec<ReportItem> {
    let Some(dict) = job.dictionary.as_ref() else {
        return Vec::new();
    };
    let rows = crate::run::command_rows(job, fine);
    let (cmds, windows, rules) = crate::run::uplink_inputs(job, dict, &rows, not_before);
    let packing = crate::uplink::pack(&cmds, &windows, &rules);
    let row = |seq: usize| rows.iter().find(|r| r.seq == seq);
    let item = |seq: Option<usize>, message: String, suggestion: String| {
        let r = seq.and_then(row);
        ReportItem {
            severity: Severity::Error,
            behavior_id: r.map(|r| r.behavior_id.clone()).unwrap_or_default(),
            behavior: r.map(|r| r.behavior.clone()).unwrap_or_default(),
            instruction: r.map(|r| r.name.clone()),
            instruction_index: None,
            field: "uplink".into(),
            coarse: None,
            fine: r.map(|r| Value::Str(r.start.clone())),
            delta: None,
            tolerance: None,
            message,
            suggestion,
            fixable: false,
        }
    };
    let what = |seq: usize| {
        row(seq).map_or_else(
            || format!("command {seq}"),
            |r| {
                format!(
                    "command {seq} {} ('{}' of {} '{}', executing at {})",
                    r.stem.as_deref().unwrap_or(&r.name),
                    r.name,
                    r.behavior_id,
                    r.behavior,
                    r.start
                )
            },
        )
    };
    let mut items = Vec::new();
    for u in &packing.unplaced {
        let (message, suggestion) = match *u {
            crate::uplink::Unplaced::NoWindow { seq } => (
                format!(
                    "{} cannot be uplinked in time: no communication window opens early enough to send it at least {} s before it executes",
                    what(seq),
                    rules.lead_s
                ),
                "start the day later, or move this work into a later window (after that window's TT&C entry)".to_string(),
            ),
            crate::uplink::Unplaced::NoRoom { seq, window } => (
                format!(
                    "{} cannot be uplinked in time: window {window} has no room left before it executes (the packages before it fill the link)",
                    what(seq)
                ),
                format!(
                    "move work to the next window (after its TT&C entry), start it later, or shorten what is commanded earlier in window {window}"
                ),
            ),
            crate::uplink::Unplaced::TooLarge { seq } => (
                format!(
                    "{} is larger, with the {} B package overhead, than a package may be ({} B)",
                    what(seq),
                    rules.overhead,
                    rules.max_package.unwrap_or(0)
                ),
                "correct the dictionary: the command's size or max_package_bytes".to_string(),
            ),
        };
        items.push(item(Some(u.seq()), message, suggestion));
    }
    for v in crate::uplink::verify(&cmds, &windows, &rules, &packing) {
        let first = v
            .package
            .and_then(|k| packing.packages.get(k))
            .and_then(|p| p.commands.first().copied());
        items.push(item(
            first,
            format!(
                "the uplink packing breaks its own rule{}: {}",
                v.package
                    .map(|k| format!(" (package {})", k + 1))
                    .unwrap_or_default(),
                v.message
            ),
            "a fault of hpom, not of the plan: report it; do not uplink".into(),
        ));
    }
    items
}
