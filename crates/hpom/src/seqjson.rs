//! SeqJSON export: uplink packages (and the whole day) as NASA-AMMOS multi-mission
//! sequences, the format of the `seq-json-schema` JSON Schema (PyPI `seq-json-schema`, npm
//! `@nasa-jpl/seq-json-schema`, 1.3.x).
//!
//! Contract: one sequence per package ([`package_sequence`]) and one for the day
//! ([`day_sequence`]), each `{"id", "metadata", "steps"}` with one `command` step per
//! command: its dictionary stem, an `ABSOLUTE` time tag (`YYYY-DDDTHH:MM:SS.fff`, UTC, the
//! AMMOS form), its arguments typed from the dictionary (`number` for floats and integers,
//! `string` for enums by name and text, `boolean`), named; the package's window, uplink
//! times, size and hash in the metadata. Pure: the caller writes the files.
//!
//! Design: docs/design/commanding.md

use crate::model::ArgType;
use crate::run::{CommandRow, RunOutput, UplinkPackage};
use crate::time::Utc;
use crate::value::Value;
use serde_json::{Value as Json, json};

/// The absolute time tag of an ISO 8601 instant (`2019-357T22:37:00.001`); the text
/// itself when it is not one.
fn time_tag(iso: &str) -> String {
    Utc::parse(iso).map_or_else(|_| iso.to_string(), Utc::to_doy)
}

fn arg(name: &str, ty: Option<ArgType>, v: &Value) -> Json {
    let (kind, value) = match (ty, v) {
        (_, Value::Bool(b)) => ("boolean", json!(b)),
        (_, Value::Int(i)) => ("number", json!(i)),
        (_, Value::Float(f)) if f.is_finite() => ("number", json!(f)),
        (_, Value::Str(s)) => ("string", json!(s)),
        (_, other) => ("string", json!(other.to_string())),
    };
    json!({"name": name, "type": kind, "value": value})
}

/// One command step.
fn step(row: &CommandRow) -> Json {
    let args: Vec<Json> = if row.stem.is_some() {
        row.args
            .iter()
            .map(|a| arg(&a.name, Some(a.ty), &a.value))
            .collect()
    } else {
        row.params.iter().map(|(k, v)| arg(k, None, v)).collect()
    };
    json!({
        "type": "command",
        "stem": row.stem.clone().unwrap_or_else(|| row.name.clone()),
        "time": {"type": "ABSOLUTE", "tag": time_tag(&row.start)},
        "args": args,
        "description": format!("{} '{}': {}", row.behavior_id, row.behavior, row.name),
        "metadata": {
            "seq": row.seq,
            "behavior_id": row.behavior_id,
            "behavior": row.behavior,
            "instruction": row.name,
            "end": time_tag(&row.end),
            "bytes": row.bytes,
        },
    })
}

/// Package `pkg` of `out` as a SeqJSON sequence named `{name}-package-{k}`.
pub fn package_sequence(name: &str, out: &RunOutput, pkg: &UplinkPackage) -> Json {
    let steps: Vec<Json> = pkg
        .commands
        .iter()
        .filter_map(|s| out.commands.iter().find(|r| r.seq == *s))
        .map(step)
        .collect();
    json!({
        "id": format!("{name}-package-{}", pkg.package),
        "metadata": {
            "generator": "hpom",
            "plan": name,
            "package": pkg.package,
            "window": pkg.window,
            "uplink_start": time_tag(&pkg.uplink_start),
            "uplink_end": time_tag(&pkg.uplink_end),
            "bytes": pkg.bytes,
            "sha256": pkg.sha256,
            "commands": pkg.commands,
        },
        "steps": steps,
    })
}

/// The whole day's commands as one SeqJSON sequence named `{name}-day`, with the
/// packages and the signed hashes in the metadata.
pub fn day_sequence(name: &str, out: &RunOutput) -> Json {
    let packages: Vec<Json> = out
        .uplink
        .iter()
        .map(|p| {
            json!({
                "package": p.package,
                "window": p.window,
                "uplink_start": time_tag(&p.uplink_start),
                "uplink_end": time_tag(&p.uplink_end),
                "bytes": p.bytes,
                "sha256": p.sha256,
            })
        })
        .collect();
    json!({
        "id": format!("{name}-day"),
        "metadata": {
            "generator": "hpom",
            "plan": name,
            "commands_sha256": out.commands_sha256,
            "uplink_sha256": out.uplink_sha256,
            "packages": packages,
        },
        "steps": out.commands.iter().map(step).collect::<Vec<_>>(),
    })
}
