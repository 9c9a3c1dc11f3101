//! The operator console: plain HTML, CSS and JavaScript modules from `crates/server/console/`,
//! embedded in the binary and served at `/` and `/console/{file}`; the same page is served at
//! `/sessions/{id}`, a deep link that opens that session. There is no build step:
//! the files in that folder are what the browser runs, and they need nothing from outside
//! (no CDN, no fonts), so the console works offline.
//!
//! Every asset is sent with its content type, `Cache-Control: no-cache` and a strong `ETag`
//! (a hash of its bytes, computed at compile time), so browsers revalidate and get a `304`
//! until the binary changes. These routes are not API: they stay out of the OpenAPI document,
//! and they are public (the console asks for an API key itself, see `auth`).

use crate::error::ApiError;
use axum::extract::Path;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

/// One embedded file.
struct Asset {
    name: &'static str,
    content_type: &'static str,
    body: &'static [u8],
    hash: u64,
}

/// 64-bit FNV-1a: a stable hash of an asset's bytes for its `ETag`.
const fn fnv1a(bytes: &[u8]) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut i = 0;
    while i < bytes.len() {
        hash ^= bytes[i] as u64;
        hash = hash.wrapping_mul(0x0100_0000_01b3);
        i += 1;
    }
    hash
}

macro_rules! asset {
    ($name:literal, $content_type:expr) => {{
        const BODY: &[u8] = include_bytes!(concat!("../../console/", $name));
        Asset {
            name: $name,
            content_type: $content_type,
            body: BODY,
            hash: fnv1a(BODY),
        }
    }};
}

const JS: &str = "text/javascript; charset=utf-8";

/// The page at `/`.
const INDEX: Asset = asset!("index.html", "text/html; charset=utf-8");

/// The files under `/console/`.
const ASSETS: &[Asset] = &[
    asset!("style.css", "text/css; charset=utf-8"),
    asset!("app.js", JS),
    asset!("api.js", JS),
    asset!("compare.js", JS),
    asset!("dom.js", JS),
    asset!("session.js", JS),
    asset!("timeline.js", JS),
    asset!("margins.js", JS),
    asset!("actions.js", JS),
    asset!("artifacts.js", JS),
    asset!("behaviors.js", JS),
    asset!("commands.js", JS),
    asset!("diff.js", JS),
    asset!("events.js", JS),
    asset!("forms.js", JS),
    asset!("iterations.js", JS),
    asset!("map.js", JS),
    asset!("operations.js", JS),
    asset!("report.js", JS),
    asset!("signoff.js", JS),
    asset!("stages.js", JS),
    asset!("stepper.js", JS),
];

/// What the console may load: only its own files and the API (blob URLs for downloads).
const CSP: &str = "default-src 'self'; script-src 'self'; style-src 'self'; \
    img-src 'self' data:; connect-src 'self'; object-src 'none'; base-uri 'none'; \
    form-action 'none'; frame-ancestors 'none'";

fn serve(asset: &Asset, request: &HeaderMap) -> Response {
    let etag = format!("\"{:016x}\"", asset.hash);
    let fresh = request
        .get(header::IF_NONE_MATCH)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.split(',').any(|t| t.trim() == etag || t.trim() == "*"));
    let mut headers = HeaderMap::new();
    headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    headers.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    if let Ok(v) = HeaderValue::from_str(&etag) {
        headers.insert(header::ETAG, v);
    }
    if fresh {
        return (StatusCode::NOT_MODIFIED, headers).into_response();
    }
    headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static(asset.content_type),
    );
    if asset.content_type.starts_with("text/html") {
        headers.insert(
            header::CONTENT_SECURITY_POLICY,
            HeaderValue::from_static(CSP),
        );
    }
    (headers, asset.body).into_response()
}

/// `GET /` and `GET /sessions/{id}`: the console's page (it reads the session from its URL).
pub async fn index(request: HeaderMap) -> Response {
    serve(&INDEX, &request)
}

/// `GET /console/{file}`: a script or style sheet of the console.
pub async fn asset(Path(file): Path<String>, request: HeaderMap) -> Result<Response, ApiError> {
    ASSETS
        .iter()
        .find(|a| a.name == file)
        .map(|a| serve(a, &request))
        .ok_or_else(|| ApiError::NotFound(format!("the console has no file {file:?}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_asset_is_utf8_and_named_once() {
        for a in ASSETS.iter().chain([&INDEX]) {
            assert!(std::str::from_utf8(a.body).is_ok(), "{}", a.name);
        }
        for a in ASSETS {
            assert_eq!(ASSETS.iter().filter(|b| b.name == a.name).count(), 1);
        }
        assert_ne!(fnv1a(b"a"), fnv1a(b"b"));
    }
}
