//! The API suite of `tests/api` on PostgreSQL: the same test files, each test on a new
//! database of the server `HPOM_TEST_POSTGRES` names (`.ci/run` starts a private one with
//! `.ci/postgres`). Built only when that variable is set at build time (the crate's build
//! script sets `cfg(hpom_pg)`), so a machine without PostgreSQL builds an empty binary;
//! `tests/api/health.rs` says so, and fails under `HPOM_REQUIRE_POSTGRES=1`.
//!
//! Left out: `schemathesis`, the Schemathesis run (it checks the OpenAPI document against the
//! handlers, which do not depend on the backend, and takes over a minute), `stored_once`,
//! which rebuilds a SQLite file as older servers left it, to test SQLite's migrations 0006
//! and 0007, and `generated_client`, the generated clients (they test the document, as the
//! Schemathesis run does).

#![cfg(hpom_pg)]
// Test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

/// Whether this binary runs the suite on PostgreSQL.
pub const POSTGRES: bool = true;

#[path = "../api/auth.rs"]
mod auth;
#[path = "../api/compare.rs"]
mod compare;
#[path = "../api/console.rs"]
mod console;
#[path = "../api/diff.rs"]
mod diff;
#[path = "../api/errors.rs"]
mod errors;
#[path = "../api/execution.rs"]
mod execution;
#[path = "../api/health.rs"]
mod health;
#[path = "../api/helpers.rs"]
mod helpers;
#[path = "../api/hostile.rs"]
mod hostile;
#[path = "../api/libraries_jobs.rs"]
mod libraries_jobs;
#[path = "../api/margins.rs"]
mod margins;
#[path = "../api/openapi.rs"]
mod openapi;
#[path = "../api/outage.rs"]
mod outage;
#[path = "../api/people.rs"]
mod people;
#[path = "../api/plan.rs"]
mod plan;
#[path = "../api/portfolio.rs"]
mod portfolio;
#[path = "../api/races.rs"]
mod races;
#[path = "../api/resume.rs"]
mod resume;
#[path = "../api_postgres/servers.rs"]
mod servers;
#[path = "../api/sessions.rs"]
mod sessions;
#[path = "../api/sse.rs"]
mod sse;
#[path = "../api/stages.rs"]
mod stages;
#[path = "../api/terrains.rs"]
mod terrains;
#[path = "../api/timeline.rs"]
mod timeline;
#[path = "../api/uplink.rs"]
mod uplink;
#[path = "../api/validate.rs"]
mod validate;
