//! Integration tests of the HTTP service over real HTTP: each test starts a server on
//! `127.0.0.1:0` over its own SQLite file (the same suite runs on PostgreSQL in
//! `tests/api_postgres`) and talks to it with reqwest. One test binary, so
//! the crate is linked once (the zero-to-production layout).

// Test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

/// Whether this binary runs the suite on PostgreSQL (`tests/api_postgres`) or on SQLite.
pub const POSTGRES: bool = false;

mod auth;
mod compare;
mod console;
mod diff;
mod errors;
mod execution;
mod generated_client;
mod health;
mod helpers;
mod hostile;
mod libraries_jobs;
mod margins;
mod openapi;
mod people;
mod plan;
mod portfolio;
mod resume;
mod schemathesis;
mod sessions;
mod sse;
mod stages;
mod stored_once;
mod terrains;
mod timeline;
mod uplink;
mod validate;
