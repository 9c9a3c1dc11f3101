//! The audit trail's recording: one middleware, inside authentication, appends every write
//! the API answered with success (any method but `GET`/`HEAD`/`OPTIONS` under `/api/v1`,
//! validation excepted) with the caller's name ([`crate::auth::Caller`]). A handler may say
//! more with an [`Audited`] response extension (what it was, the session, the revision it
//! produced); without one the entry names the route and the `Location` it made.
//!
//! The entry is appended after the write commits and before the response leaves: a server
//! killed between the two loses that entry, not the write (whose rows keep their own
//! account: sign-offs their signer, the session its history). A failing append is logged
//! as an error and the response still goes out, as the write it reports is done.

use crate::auth::Caller;
use crate::state::AppState;
use axum::extract::{MatchedPath, Request, State};
use axum::http::{Method, header};
use axum::middleware::Next;
use axum::response::Response;
use store::{NewAudit, SessionId};

/// What a handler tells the audit trail about its write.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Audited {
    /// What it was, in words.
    pub what: String,
    /// The resource it made or touched.
    pub resource: Option<String>,
    /// The session concerned.
    pub session: Option<SessionId>,
    /// The session's revision it produced.
    pub revision: Option<i64>,
}

impl Audited {
    /// A write to session `id` that produced `revision`.
    pub fn session(what: impl Into<String>, id: SessionId, revision: i64) -> Self {
        Audited {
            what: what.into(),
            resource: Some(format!("/api/v1/sessions/{id}")),
            session: Some(id),
            revision: Some(revision),
        }
    }
}

/// Whether a request is a write the trail records.
fn is_recorded(method: &Method, route: &str) -> bool {
    !matches!(*method, Method::GET | Method::HEAD | Method::OPTIONS)
        && route.starts_with("/api/v1/")
        && route != "/api/v1/validate"
}

/// The session a path names (`/api/v1/sessions/{id}/...`).
fn session_in(path: &str) -> Option<SessionId> {
    path.strip_prefix("/api/v1/sessions/")?
        .split('/')
        .next()?
        .parse()
        .ok()
}

/// The middleware.
pub async fn record(State(state): State<AppState>, req: Request, next: Next) -> Response {
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map(|m| m.as_str().to_string());
    let Some(route) = route.filter(|r| is_recorded(req.method(), r)) else {
        return next.run(req).await;
    };
    let method = req.method().to_string();
    let path = req.uri().path().to_string();
    let caller = req.extensions().get::<Caller>().cloned();
    let response = next.run(req).await;
    if !response.status().is_success() {
        return response;
    }
    let note = response.extensions().get::<Audited>().cloned();
    let location = response
        .headers()
        .get(header::LOCATION)
        .and_then(|v| v.to_str().ok())
        .map(str::to_string);
    let (actor, role) = caller.map_or_else(
        || (crate::auth::LOCAL.to_string(), "admin".to_string()),
        |c| (c.name, c.role.as_str().to_string()),
    );
    let note = note.unwrap_or_default();
    let entry = NewAudit {
        what: if note.what.is_empty() {
            format!("{method} {route}")
        } else {
            note.what
        },
        resource: note.resource.or(location),
        session: note.session.or_else(|| session_in(&path)),
        revision: note.revision,
        actor,
        role,
        method,
        route,
        path,
        status: response.status().as_u16(),
    };
    if let Err(e) = state.store.append_audit(&entry).await {
        tracing::error!(error = %e, route = %entry.route, actor = %entry.actor,
            "the audit trail did not take a write that succeeded");
    }
    response
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_are_recorded_reads_and_validation_are_not() {
        assert!(is_recorded(&Method::POST, "/api/v1/jobs"));
        assert!(is_recorded(&Method::DELETE, "/api/v1/plan/{id}"));
        assert!(!is_recorded(&Method::GET, "/api/v1/jobs"));
        assert!(!is_recorded(&Method::POST, "/api/v1/validate"));
        assert!(!is_recorded(&Method::POST, "/sessions/{id}"));
    }

    #[test]
    fn the_session_is_read_from_the_path() {
        let id = SessionId::new();
        assert_eq!(
            session_in(&format!("/api/v1/sessions/{id}/actions")),
            Some(id)
        );
        assert_eq!(session_in("/api/v1/jobs"), None);
    }
}
