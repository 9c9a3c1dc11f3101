//! Parameter values and types shared by the four layers.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::fmt;

/// A point of the job's local metric frame (x east, y north, metres).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Point {
    /// Metres east of the frame's origin.
    pub x: f64,
    /// Metres north of the frame's origin.
    pub y: f64,
}

impl Point {
    /// Euclidean distance in metres.
    pub fn distance(self, other: Point) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }

    /// Azimuth from `self` to `other`, degrees from north through east, in `[0, 360)`.
    pub fn heading_to(self, other: Point) -> f64 {
        (other.x - self.x)
            .atan2(other.y - self.y)
            .to_degrees()
            .rem_euclid(360.0)
    }
}

/// A computed or given value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum Value {
    /// `true` / `false`.
    Bool(bool),
    /// A whole number.
    Int(i64),
    /// A real number.
    Float(f64),
    /// Text, an enum member or a waypoint name.
    Str(String),
    /// A point in the local frame.
    Point(Point),
    /// A list (a path is a list of points).
    List(Vec<Value>),
}

impl Value {
    /// The number inside, if numeric.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(*i as f64),
            Value::Float(f) => Some(*f),
            _ => None,
        }
    }

    /// The boolean inside.
    pub fn as_bool(&self) -> Option<bool> {
        match self {
            Value::Bool(b) => Some(*b),
            _ => None,
        }
    }

    /// The text inside.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::Str(s) => Some(s),
            _ => None,
        }
    }

    /// A short name of the value's kind, for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Value::Bool(_) => "bool",
            Value::Int(_) => "int",
            Value::Float(_) => "float",
            Value::Str(_) => "string",
            Value::Point(_) => "point",
            Value::List(_) => "list",
        }
    }

    /// The value as JSON.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }

    /// Reads a JSON value (any shape [`Value`] has).
    pub fn from_json(v: &serde_json::Value) -> Option<Value> {
        serde_json::from_value(v.clone()).ok()
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Bool(b) => write!(f, "{b}"),
            Value::Int(i) => write!(f, "{i}"),
            Value::Float(x) => write!(f, "{}", round_for_display(*x)),
            Value::Str(s) => f.write_str(s),
            Value::Point(p) => write!(
                f,
                "({}, {})",
                round_for_display(p.x),
                round_for_display(p.y)
            ),
            Value::List(items) => {
                f.write_str("[")?;
                for (i, v) in items.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{v}")?;
                }
                f.write_str("]")
            }
        }
    }
}

/// A number rounded to six decimals for display.
pub fn round_for_display(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// The type of a parameter (SPEC §2 layer 4; the list plus `path`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ParamType {
    /// A whole number.
    Int,
    /// A real number.
    Float,
    /// `true` or `false`.
    Bool,
    /// Free text.
    String,
    /// One of a declared list of names (`values`).
    Enum,
    /// An angle in degrees.
    Angle,
    /// A duration in seconds.
    Duration,
    /// A waypoint name or a point `{x, y}` of the local frame.
    Position,
    /// A list of points (a sub-planner's path).
    Path,
}

impl ParamType {
    /// Whether the type holds numbers.
    pub fn is_numeric(self) -> bool {
        matches!(
            self,
            ParamType::Int | ParamType::Float | ParamType::Angle | ParamType::Duration
        )
    }

    /// Checks (and normalises) `v` as a value of this type; `values` are an enum's members.
    pub fn admit(self, v: &Value, values: &[String]) -> Result<Value, String> {
        let bad = || {
            Err(format!(
                "expected {} but found {} '{v}'",
                self.name(),
                v.kind()
            ))
        };
        match (self, v) {
            (ParamType::Int, Value::Int(_)) => Ok(v.clone()),
            (ParamType::Int, Value::Float(f)) if f.fract() == 0.0 && f.is_finite() => {
                Ok(Value::Int(*f as i64))
            }
            (ParamType::Float | ParamType::Angle | ParamType::Duration, Value::Int(i)) => {
                Ok(Value::Float(*i as f64))
            }
            (ParamType::Float | ParamType::Angle | ParamType::Duration, Value::Float(f)) => {
                if f.is_finite() {
                    Ok(v.clone())
                } else {
                    Err(format!("expected a finite {} but found {f}", self.name()))
                }
            }
            (ParamType::Bool, Value::Bool(_)) | (ParamType::String, Value::Str(_)) => Ok(v.clone()),
            (ParamType::Enum, Value::Str(s)) => {
                if values.iter().any(|x| x == s) {
                    Ok(v.clone())
                } else {
                    Err(format!(
                        "'{s}' is not one of {}",
                        values
                            .iter()
                            .map(|x| format!("'{x}'"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ))
                }
            }
            (ParamType::Position, Value::Str(_) | Value::Point(_)) => Ok(v.clone()),
            (ParamType::Path, Value::List(items))
                if items.iter().all(|p| matches!(p, Value::Point(_))) =>
            {
                Ok(v.clone())
            }
            _ => bad(),
        }
    }

    /// The type's name as written in a library.
    pub fn name(self) -> &'static str {
        match self {
            ParamType::Int => "int",
            ParamType::Float => "float",
            ParamType::Bool => "bool",
            ParamType::String => "string",
            ParamType::Enum => "enum",
            ParamType::Angle => "angle",
            ParamType::Duration => "duration",
            ParamType::Position => "position",
            ParamType::Path => "path",
        }
    }
}
