//! Extractors whose rejections are [`ApiError`]s: JSON bodies, path ids and query strings
//! never answer with axum's bare-text rejections.

use crate::error::ApiError;
use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, PathRejection, QueryRejection};
use axum::extract::{FromRequest, FromRequestParts, Path, Query, RawPathParams, Request};
use axum::http::header;
use axum::http::request::Parts;
use serde::de::DeserializeOwned;
use serde_json::{Value, json};

/// A JSON body. Syntax errors are `400 malformed_json` (with line and column); content that
/// does not fit the type (wrong types, missing or unknown fields) is `422 invalid_body` with
/// the JSON pointer of the offending value; a body over the limit is `413`; another content
/// type is `415`.
#[derive(Debug, Clone, Copy, Default)]
pub struct ApiJson<T>(pub T);

/// The request's media type without parameters, in lower case (`""` without one).
fn media_type(req: &Request) -> String {
    let Some(ct) = req.headers().get(header::CONTENT_TYPE) else {
        return String::new();
    };
    let Ok(ct) = ct.to_str() else {
        return String::new();
    };
    ct.split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase()
}

fn is_json(req: &Request) -> bool {
    let essence = media_type(req);
    essence == "application/json"
        || (essence.starts_with("application/") && essence.ends_with("+json"))
}

/// A GeoTIFF body: `content-type: image/tiff` (parameters allowed, e.g.
/// `image/tiff; application=geotiff`), else `415 unsupported_media_type`; a body over the
/// route's limit ([`BodyLimit`]) is `413`. The bytes are not looked at here.
#[derive(Debug, Clone, Default)]
pub struct TiffBody(pub Bytes);

impl<S> FromRequest<S> for TiffBody
where
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, ApiError> {
        if media_type(&req) != "image/tiff" {
            return Err(ApiError::UnsupportedMediaType(
                "expected a GeoTIFF body with content type image/tiff".into(),
            ));
        }
        let limit = req
            .extensions()
            .get::<BodyLimit>()
            .map_or(crate::config::DEFAULT_BODY_LIMIT, |l| l.0);
        Bytes::from_request(req, state)
            .await
            .map(TiffBody)
            .map_err(|e| bytes_error(e, limit))
    }
}

/// Turns a JSON path (`a.b[2]`) from serde_path_to_error into a JSON pointer (`/a/b/2`).
fn pointer(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for seg in path.iter() {
        out.push('/');
        match seg {
            Segment::Seq { index } => out.push_str(&index.to_string()),
            Segment::Map { key } | Segment::Enum { variant: key } => {
                out.push_str(&key.replace('~', "~0").replace('/', "~1"))
            }
            Segment::Unknown => out.push('?'),
        }
    }
    out
}

/// Parses `bytes` as JSON into `T`, with the errors of [`ApiJson`]: first the syntax (400),
/// then the fit to `T` (422), so that a malformed body is never reported as a wrong field.
pub fn parse_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    let value: Value = serde_json::from_slice(bytes).map_err(|e| ApiError::BadRequest {
        code: "malformed_json",
        message: format!("the body is not valid JSON: {e}"),
        details: json!({"line": e.line(), "column": e.column()}),
    })?;
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = pointer(e.path());
        let what = e.into_inner().to_string();
        let shown = if path.is_empty() { "/" } else { path.as_str() };
        ApiError::Unprocessable {
            code: "invalid_body",
            message: format!("{shown}: {what}"),
            details: json!({"errors": [{"path": path, "message": what}]}),
        }
    })
}

impl<S, T> FromRequest<S> for ApiJson<T>
where
    S: Send + Sync,
    T: DeserializeOwned,
{
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, ApiError> {
        if !is_json(&req) {
            return Err(ApiError::UnsupportedMediaType(
                "expected a body with content type application/json".into(),
            ));
        }
        let limit = req
            .extensions()
            .get::<BodyLimit>()
            .map_or(crate::config::DEFAULT_BODY_LIMIT, |l| l.0);
        let bytes = Bytes::from_request(req, state)
            .await
            .map_err(|e| bytes_error(e, limit))?;
        parse_json(&bytes).map(ApiJson)
    }
}

/// The body limit in force, put in the request extensions by the router so that rejections
/// can name it.
#[derive(Clone, Copy, Debug)]
pub struct BodyLimit(pub usize);

fn bytes_error(e: BytesRejection, limit: usize) -> ApiError {
    if e.status() == axum::http::StatusCode::PAYLOAD_TOO_LARGE {
        ApiError::PayloadTooLarge { limit }
    } else {
        ApiError::bad_request("unreadable_body", format!("cannot read the body: {e}"))
    }
}

/// A path parameter (an id). A value that does not parse is `400 invalid_id`.
#[derive(Debug, Clone, Copy)]
pub struct ApiPath<T>(pub T);

impl<S, T> FromRequestParts<S> for ApiPath<T>
where
    S: Send + Sync,
    T: DeserializeOwned + Send,
{
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        match Path::<T>::from_request_parts(parts, state).await {
            Ok(Path(v)) => Ok(ApiPath(v)),
            Err(PathRejection::FailedToDeserializePathParams(e)) => {
                use axum::extract::path::ErrorKind;
                // Name what was expected: a UUID for ids, an integer for iteration numbers.
                let (key, value, expected) = match e.kind() {
                    ErrorKind::ParseErrorAtKey {
                        key,
                        value,
                        expected_type,
                    } => (key.clone(), value.clone(), expected_of(expected_type)),
                    ErrorKind::DeserializeError { key, value, .. } => {
                        (key.clone(), value.clone(), "a UUID")
                    }
                    // A tuple of parameters reports the position: name it from the route.
                    ErrorKind::ParseErrorAtIndex {
                        index,
                        value,
                        expected_type,
                    } => {
                        let names = RawPathParams::from_request_parts(parts, state).await;
                        let key = names
                            .ok()
                            .and_then(|p| p.iter().nth(*index).map(|(k, _)| k.to_string()))
                            .unwrap_or_else(|| "id".into());
                        (key, value.clone(), expected_of(expected_type))
                    }
                    ErrorKind::ParseError {
                        value,
                        expected_type,
                    } => ("id".into(), value.clone(), expected_of(expected_type)),
                    _ => ("id".into(), String::new(), "a UUID"),
                };
                Err(ApiError::BadRequest {
                    code: "invalid_id",
                    message: format!("{value:?} is not a valid {key}: expected {expected}"),
                    details: json!({"parameter": key, "value": value}),
                })
            }
            Err(e) => Err(ApiError::Internal(format!("path extraction: {e}"))),
        }
    }
}

/// What a path segment of Rust type `expected_type` should look like, for people.
fn expected_of(expected_type: &str) -> &'static str {
    if expected_type.contains("Uuid") || expected_type.contains("Id") {
        "a UUID"
    } else if ["i64", "u64", "i32", "u32", "usize"].contains(&expected_type) {
        "an integer"
    } else {
        "another value"
    }
}

/// Deserializes an integer field of a request body, also from a JSON number with a zero
/// fraction (`3619.0`): JSON Schema's `integer`, which the OpenAPI document states, is any
/// number whose fraction is zero, so a client validating against the document may send one.
/// Anything else (a fraction, out of range, not a number) is refused as serde would.
pub fn integer<'de, D, T>(deserializer: D) -> Result<T, D::Error>
where
    D: serde::Deserializer<'de>,
    T: TryFrom<i64> + TryFrom<u64>,
{
    use serde::Deserialize;
    use serde::de::Error;
    let n = serde_json::Number::deserialize(deserializer)?;
    let out_of_range = || D::Error::custom(format!("{n} is out of range"));
    if let Some(i) = n.as_i64() {
        return T::try_from(i).map_err(|_| out_of_range());
    }
    if let Some(u) = n.as_u64() {
        return T::try_from(u).map_err(|_| out_of_range());
    }
    match n.as_f64() {
        // Every integral float below 2^63 in magnitude converts to i64 exactly.
        Some(f) if f.fract() == 0.0 && f.abs() < (1u64 << 63) as f64 => {
            T::try_from(f as i64).map_err(|_| out_of_range())
        }
        _ => Err(D::Error::custom(format!(
            "invalid type: {n}, expected an integer"
        ))),
    }
}

/// A query string. A value that does not parse is `400 invalid_query`.
#[derive(Debug, Clone, Copy, Default)]
pub struct ApiQuery<T>(pub T);

impl<S, T> FromRequestParts<S> for ApiQuery<T>
where
    S: Send + Sync,
    T: DeserializeOwned + Send,
{
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        match Query::<T>::from_request_parts(parts, state).await {
            Ok(Query(v)) => Ok(ApiQuery(v)),
            Err(QueryRejection::FailedToDeserializeQueryString(e)) => Err(ApiError::BadRequest {
                code: "invalid_query",
                message: e.body_text(),
                details: Value::Null,
            }),
            Err(e) => Err(ApiError::bad_request("invalid_query", e.body_text())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    struct Counts {
        #[serde(deserialize_with = "integer")]
        revision: i64,
        #[serde(deserialize_with = "integer")]
        operation: usize,
    }

    #[test]
    fn integers_may_come_with_a_zero_fraction() {
        let c: Counts = parse_json(br#"{"revision": 3619.0, "operation": 2}"#).unwrap();
        assert_eq!((c.revision, c.operation), (3619, 2));
        let c: Counts = parse_json(br#"{"revision": -1, "operation": 1e2}"#).unwrap();
        assert_eq!((c.revision, c.operation), (-1, 100));
        // A fraction, a negative index, a string: refused at the field's pointer.
        for (body, pointer) in [
            (r#"{"revision": 1.5, "operation": 0}"#, "/revision"),
            (r#"{"revision": 0, "operation": -1}"#, "/operation"),
            (r#"{"revision": 0, "operation": -1.0}"#, "/operation"),
            (r#"{"revision": "1", "operation": 0}"#, "/revision"),
            (r#"{"revision": 1e300, "operation": 0}"#, "/revision"),
        ] {
            let e = parse_json::<Counts>(body.as_bytes()).unwrap_err();
            let p = e.problem();
            assert_eq!(p.code, "invalid_body", "{body}");
            assert_eq!(p.details["errors"][0]["path"], pointer, "{body}: {p:?}");
        }
    }
}
