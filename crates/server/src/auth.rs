//! Bearer API keys and roles: one policy table, [`required_role`], applied by one middleware.

use crate::config::Role;
use crate::error::ApiError;
use crate::state::AppState;
use axum::extract::{MatchedPath, Request, State};
use axum::http::{Method, header};
use axum::middleware::Next;
use axum::response::Response;
use serde_json::json;

/// The role a request needs: `None` for public routes (health, the docs, the console page).
///
/// Reading (`GET`) needs `viewer`, and so does `POST /api/v1/validate` (it changes nothing);
/// creating libraries and reading the audit trail need `admin`; every other change (planning runs, jobs, later session
/// actions) needs `operator`.
pub fn required_role(method: &Method, route: &str) -> Option<Role> {
    let public = !route.starts_with("/api/v1/")
        || route == "/api/v1/openapi.json"
        || route.starts_with("/api/v1/docs");
    if public {
        return None;
    }
    Some(match (method.as_str(), route) {
        ("GET" | "HEAD", "/api/v1/audit") => Role::Admin,
        ("GET" | "HEAD" | "OPTIONS", _) => Role::Viewer,
        ("POST", "/api/v1/validate") => Role::Viewer,
        ("POST", "/api/v1/libraries") => Role::Admin,
        _ => Role::Operator,
    })
}

/// Who is calling: the name and role of the key presented. Without keys (authentication
/// off, loopback only) every caller is [`LOCAL`] with every role; a public route called
/// without a key is [`ANONYMOUS`], a viewer.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Caller {
    /// The key holder's name: what every write of theirs is recorded under.
    pub name: String,
    /// The role.
    pub role: Role,
    /// Whether the name comes from a key (authentication on).
    pub authenticated: bool,
}

/// The actor of writes made with authentication off.
pub const LOCAL: &str = "local";

/// The caller of a public route without a key.
pub const ANONYMOUS: &str = "anonymous";

/// The middleware: checks the bearer key against the policy and records the [`Caller`].
pub async fn authenticate(
    State(state): State<AppState>,
    mut req: Request,
    next: Next,
) -> Result<Response, ApiError> {
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map(|m| m.as_str().to_string());
    let needed = route
        .as_deref()
        .and_then(|r| required_role(req.method(), r));
    let keys = &state.config.keys;
    let caller = if keys.is_empty() {
        Caller {
            name: LOCAL.into(),
            role: Role::Admin,
            authenticated: false,
        }
    } else {
        let anonymous = Caller {
            name: ANONYMOUS.into(),
            role: Role::Viewer,
            authenticated: false,
        };
        match bearer(&req) {
            Some(key) => match keys.holder_of(key) {
                Some(h) => Caller {
                    name: h.name,
                    role: h.role,
                    authenticated: true,
                },
                None if needed.is_none() => anonymous,
                None => return Err(ApiError::Unauthorized("the API key is not valid".into())),
            },
            None if needed.is_none() => anonymous,
            None => {
                return Err(ApiError::Unauthorized(
                    "an API key is required: send the header Authorization: Bearer KEY".into(),
                ));
            }
        }
    };
    let role = caller.role;
    if let Some(needed) = needed
        && role < needed
    {
        return Err(ApiError::Forbidden {
            message: format!(
                "this needs the {} role; the key has the {} role",
                needed.as_str(),
                role.as_str()
            ),
            details: json!({"required": needed.as_str(), "role": role.as_str()}),
        });
    }
    req.extensions_mut().insert(caller);
    Ok(next.run(req).await)
}

fn bearer(req: &Request) -> Option<&str> {
    let value = req.headers().get(header::AUTHORIZATION)?.to_str().ok()?;
    let (scheme, key) = value.trim().split_once(' ')?;
    scheme.eq_ignore_ascii_case("bearer").then(|| key.trim())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn policy() {
        let get = Method::GET;
        let post = Method::POST;
        assert_eq!(required_role(&get, "/healthz"), None);
        assert_eq!(required_role(&get, "/api/v1/openapi.json"), None);
        assert_eq!(required_role(&get, "/api/v1/docs/{*rest}"), None);
        assert_eq!(required_role(&get, "/api/v1/jobs"), Some(Role::Viewer));
        assert_eq!(required_role(&post, "/api/v1/validate"), Some(Role::Viewer));
        assert_eq!(required_role(&post, "/api/v1/plan"), Some(Role::Operator));
        assert_eq!(
            required_role(&Method::DELETE, "/api/v1/plan/{id}"),
            Some(Role::Operator)
        );
        assert_eq!(required_role(&post, "/api/v1/libraries"), Some(Role::Admin));
        assert_eq!(required_role(&get, "/api/v1/audit"), Some(Role::Admin));
    }
}
