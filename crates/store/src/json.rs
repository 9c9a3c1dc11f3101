//! Stored JSON passed on as it is.

use serde::{Serialize, Serializer};
use serde_json::Value;
use serde_json::value::RawValue;

/// JSON text read from the store, checked to be one JSON value but not parsed into a tree:
/// what a reader passes on unchanged (a session's summary, which every GET of a session
/// returns). Checking costs a scan; building and dropping a tree and writing it out again
/// cost several times more, and that was most of a session GET.
#[derive(Clone, Debug)]
pub struct JsonText(Box<RawValue>);

impl JsonText {
    /// Checks stored text (`what` names it in the error).
    pub(crate) fn parse(what: &str, text: String) -> crate::Result<Self> {
        RawValue::from_string(text)
            .map(JsonText)
            .map_err(|e| crate::StoreError::Corrupt(format!("{what}: {e}")))
    }

    /// The text of a value.
    pub fn from_value(v: &Value) -> Self {
        // A `Value` always serialises (its map keys are strings).
        JsonText(serde_json::value::to_raw_value(v).unwrap_or_else(|_| RawValue::NULL.to_owned()))
    }

    /// The text of a value of any serialisable type, written straight from it (no tree).
    pub fn of<T: Serialize + ?Sized>(v: &T) -> Result<Self, serde_json::Error> {
        serde_json::value::to_raw_value(v).map(JsonText)
    }

    /// The JSON text.
    pub fn get(&self) -> &str {
        self.0.get()
    }

    /// The JSON text, owned.
    pub fn into_string(self) -> String {
        Box::<str>::from(self.0).into_string()
    }

    /// The value as a tree, for a reader that looks inside.
    pub fn to_value(&self) -> Value {
        // Checked JSON parses.
        serde_json::from_str(self.get()).unwrap_or(Value::Null)
    }

    /// Reads fields of the top-level object into `T` (unknown fields skipped without
    /// building them).
    pub fn read<'a, T: serde::Deserialize<'a>>(&'a self) -> Result<T, serde_json::Error> {
        serde_json::from_str(self.get())
    }
}

impl PartialEq for JsonText {
    /// Equal as values (key order and spacing aside).
    fn eq(&self, other: &Self) -> bool {
        self.get() == other.get() || self.to_value() == other.to_value()
    }
}

impl Serialize for JsonText {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn passes_text_through_and_refuses_what_is_not_json() {
        let t = JsonText::parse("summary", r#"{"b":1,"a":[true]}"#.into()).unwrap();
        #[derive(Serialize)]
        struct View<'a> {
            state: &'a JsonText,
        }
        assert_eq!(
            serde_json::to_string(&View { state: &t }).unwrap(),
            r#"{"state":{"b":1,"a":[true]}}"#,
            "as stored, not re-ordered"
        );
        assert_eq!(t, JsonText::from_value(&json!({"a": [true], "b": 1})));
        let e = JsonText::parse("session summary", "{\"a\":".into()).unwrap_err();
        assert!(e.to_string().contains("session summary"), "{e}");
        #[derive(serde::Deserialize)]
        struct Flag {
            #[serde(default)]
            a: Vec<bool>,
        }
        assert_eq!(t.read::<Flag>().unwrap().a, [true]);
    }
}
