//! The document's shape for code generators: the same instances allowed and refused, stated in
//! forms that mainstream client generators (openapi-python-client, openapi-typescript) read
//! whole. Three forms trip them, and [`shape`] restates each:
//!
//! - a tagged union whose variants are inline objects (the serde enums with `tag = "type"`,
//!   `Action`): each variant becomes a component of its own (`Action` + the tag in
//!   PascalCase, e.g. `ActionChooseOption`) and the union a `oneOf` of references with a
//!   `discriminator` mapping each tag to its variant;
//! - a union that holds itself without an object in between (`hpom.Value`'s list of
//!   values): a generator can type a recursion only through an object's properties (a
//!   model), so the inner reference is stated as `{"not": {"not": {"$ref": ...}}}`, which a
//!   JSON Schema validator (and Schemathesis' generator) reads as the reference itself and a
//!   generator, ignoring `not`, as any JSON;
//! - a `oneOf` of string constants, each with its description (schemars' form of a
//!   documented unit enum, e.g. `hpom.ParamType`): openapi-python-client's parser of such a
//!   union takes only the first constant, so it is stated as the `enum` it is, the constants'
//!   descriptions listed in the schema's description.
//!
//! Design: docs/design/openapi-for-generators.md

use serde_json::{Map, Value, json};

/// The prefix of a reference to a component schema.
const SCHEMAS: &str = "#/components/schemas/";

/// Restates the tagged unions and the self-holding unions of the document's component
/// schemas (the module docs).
pub fn shape(doc: &mut Value) {
    let Some(schemas) = doc
        .pointer_mut("/components/schemas")
        .and_then(Value::as_object_mut)
    else {
        return;
    };
    name_tagged_variants(schemas);
    enumerate_constants(schemas);
    let names: Vec<String> = schemas.keys().cloned().collect();
    for name in names {
        if let Some(schema) = schemas.get_mut(&name)
            && is_union(schema)
        {
            hide_self_references(schema, &format!("{SCHEMAS}{name}"));
        }
    }
}

/// Restates every `oneOf` or `anyOf` of string constants in the component schemas as an
/// `enum` of them (the module docs).
fn enumerate_constants(schemas: &mut Map<String, Value>) {
    for schema in schemas.values_mut() {
        enumerate_in(schema);
    }
}

/// [`enumerate_constants`] on one schema and everything under it.
fn enumerate_in(v: &mut Value) {
    match v {
        Value::Object(m) => {
            for key in ["oneOf", "anyOf"] {
                let Some(Value::Array(branches)) = m.get(key) else {
                    continue;
                };
                let constants: Option<Vec<(String, Option<String>)>> =
                    branches.iter().map(string_constant).collect();
                let Some(constants) = constants.filter(|c| !c.is_empty()) else {
                    continue;
                };
                m.remove(key);
                let mut description: Vec<String> = m
                    .get("description")
                    .and_then(Value::as_str)
                    .map(|d| vec![d.to_string(), String::new()])
                    .unwrap_or_default();
                for (c, d) in &constants {
                    description.push(match d {
                        Some(d) => format!("- `{c}`: {d}"),
                        None => format!("- `{c}`"),
                    });
                }
                m.insert("type".into(), json!("string"));
                let values: Vec<&String> = constants.iter().map(|(c, _)| c).collect();
                m.insert("enum".into(), json!(values));
                m.insert("description".into(), json!(description.join("\n")));
            }
            m.values_mut().for_each(enumerate_in);
        }
        Value::Array(a) => a.iter_mut().for_each(enumerate_in),
        _ => {}
    }
}

/// A branch that is a string constant and nothing else (beside `type: string` and a
/// description): the constant and the description.
fn string_constant(branch: &Value) -> Option<(String, Option<String>)> {
    let m = branch.as_object()?;
    let c = m.get("const")?.as_str()?;
    let only = m.iter().all(|(k, v)| match k.as_str() {
        "const" | "description" => true,
        "type" => v == "string",
        _ => false,
    });
    only.then(|| {
        let d = m
            .get("description")
            .and_then(Value::as_str)
            .map(String::from);
        (c.to_string(), d)
    })
}

/// The property that tags the variants of a serde enum with `tag = "type"`.
const TAG: &str = "type";

/// The tag of an inline object variant of a tagged union: its `type` property's one value,
/// when the property is required.
fn variant_tag(variant: &Value) -> Option<&str> {
    let required = variant.get("required")?.as_array()?;
    if variant.get("$ref").is_some() || !required.iter().any(|r| r == TAG) {
        return None;
    }
    match variant
        .pointer(&format!("/properties/{TAG}/enum"))?
        .as_array()?
        .as_slice()
    {
        [Value::String(tag)] => Some(tag),
        _ => None,
    }
}

/// `set_behavior_parameter` as `SetBehaviorParameter`.
fn pascal_case(tag: &str) -> String {
    tag.split(['_', '-'])
        .map(|word| {
            let mut chars = word.chars();
            chars.next().map_or_else(String::new, |first| {
                first.to_uppercase().chain(chars).collect::<String>()
            })
        })
        .collect()
}

/// Moves the inline variants of each tagged union among `schemas` to components of their
/// own and gives the union a discriminator. A union with a variant that is not tagged, or
/// whose variant names are taken, stays as it is.
fn name_tagged_variants(schemas: &mut Map<String, Value>) {
    let unions: Vec<String> = schemas
        .iter()
        .filter(|(_, s)| {
            s.get("oneOf")
                .and_then(Value::as_array)
                .is_some_and(|v| !v.is_empty() && v.iter().all(|v| variant_tag(v).is_some()))
        })
        .map(|(name, _)| name.clone())
        .collect();
    for union in unions {
        let Some(variants) = schemas
            .get(&union)
            .and_then(|s| s.get("oneOf"))
            .and_then(Value::as_array)
            .cloned()
        else {
            continue;
        };
        let named: Vec<(String, String, Value)> = variants
            .into_iter()
            .filter_map(|v| {
                let tag = variant_tag(&v)?.to_string();
                Some((format!("{union}{}", pascal_case(&tag)), tag, v))
            })
            .collect();
        if named.iter().any(|(name, _, _)| schemas.contains_key(name)) {
            continue;
        }
        let mut refs = Vec::new();
        let mut mapping = Map::new();
        for (name, tag, variant) in named {
            refs.push(json!({"$ref": format!("{SCHEMAS}{name}")}));
            mapping.insert(tag, json!(format!("{SCHEMAS}{name}")));
            schemas.insert(name, variant);
        }
        if let Some(schema) = schemas.get_mut(&union).and_then(Value::as_object_mut) {
            schema.insert("oneOf".into(), Value::Array(refs));
            schema.insert(
                "discriminator".into(),
                json!({"propertyName": TAG, "mapping": mapping}),
            );
        }
    }
}

/// Whether a component is a union (`anyOf` or `oneOf`), which generators do not make a model
/// of.
fn is_union(schema: &Value) -> bool {
    schema.get("anyOf").is_some() || schema.get("oneOf").is_some()
}

/// States each reference to `target` in `v` that is not under an object's properties as a
/// double negation of it (the module docs), with a description that says so unless one
/// stands beside the reference already (it stays).
fn hide_self_references(v: &mut Value, target: &str) {
    match v {
        Value::Object(m) => {
            if m.get("$ref").and_then(Value::as_str) == Some(target) {
                let reference = m.remove("$ref").unwrap_or(Value::Null);
                m.insert("not".into(), json!({"not": {"$ref": reference}}));
                let name = target.strip_prefix(SCHEMAS).unwrap_or(target);
                m.entry("description").or_insert_with(|| {
                    json!(format!(
                        "A `{name}`, stated as a double `not`: code generators, which cannot \
                         type a union that holds itself, read any JSON here"
                    ))
                });
                return;
            }
            for (key, x) in m.iter_mut() {
                // Through a model's properties (or `not`), generators follow a recursion.
                if !matches!(key.as_str(), "properties" | "additionalProperties" | "not") {
                    hide_self_references(x, target);
                }
            }
        }
        Value::Array(a) => a.iter_mut().for_each(|x| hide_self_references(x, target)),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tagged_union_gets_named_variants_and_a_discriminator() {
        let mut doc = json!({"components": {"schemas": {"Act": {"oneOf": [
            {"type": "object", "required": ["type"], "properties": {"type": {"type": "string", "enum": ["go_on"]}}},
            {"type": "object", "required": ["type", "n"], "properties": {"type": {"type": "string", "enum": ["stop"]}, "n": {"type": "integer"}}},
        ]}}}});
        shape(&mut doc);
        let s = &doc["components"]["schemas"];
        assert_eq!(s["Act"]["oneOf"][0]["$ref"], "#/components/schemas/ActGoOn");
        assert_eq!(
            s["Act"]["discriminator"]["mapping"]["stop"],
            "#/components/schemas/ActStop"
        );
        assert_eq!(s["ActStop"]["required"], json!(["type", "n"]));
    }

    #[test]
    fn a_union_with_an_untagged_variant_stays() {
        let before = json!({"components": {"schemas": {"U": {"oneOf": [
            {"type": "object", "required": ["type"], "properties": {"type": {"type": "string", "enum": ["a"]}}},
            {"type": "null"},
        ]}}}});
        let mut doc = before.clone();
        shape(&mut doc);
        assert_eq!(doc, before);
    }

    #[test]
    fn a_union_of_string_constants_is_an_enum() {
        let mut doc = json!({"components": {"schemas": {"K": {"description": "Kinds.", "oneOf": [
            {"type": "string", "const": "a", "description": "First."},
            {"type": "string", "const": "b"},
        ]}, "M": {"oneOf": [{"const": "a"}, {"type": "integer", "const": 1}]}}}});
        shape(&mut doc);
        let s = &doc["components"]["schemas"];
        assert_eq!(
            s["K"],
            json!({"type": "string", "enum": ["a", "b"], "description": "Kinds.\n\n- `a`: First.\n- `b`"})
        );
        assert!(s["M"]["oneOf"].is_array(), "{}", s["M"]);
    }

    #[test]
    fn a_self_reference_outside_a_model_is_negated_twice() {
        let mut doc = json!({"components": {"schemas": {"V": {"anyOf": [
            {"type": "string"},
            {"type": "array", "items": {"$ref": "#/components/schemas/V", "description": "d"}},
            {"type": "object", "properties": {"v": {"$ref": "#/components/schemas/V"}}},
        ]}}}});
        shape(&mut doc);
        let v = &doc["components"]["schemas"]["V"]["anyOf"];
        assert_eq!(
            v[1]["items"],
            json!({"description": "d", "not": {"not": {"$ref": "#/components/schemas/V"}}})
        );
        assert_eq!(v[2]["properties"]["v"]["$ref"], "#/components/schemas/V");
    }
}
