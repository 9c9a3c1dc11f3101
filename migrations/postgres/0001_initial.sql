-- The hpom service's schema on PostgreSQL: the same tables, columns and rules as the SQLite
-- migrations 0001-0005 (crates/store runs the same queries on both), written for PostgreSQL.
--
-- Differences from SQLite, and why:
-- - ids are TEXT with the "C" collation, so that `ORDER BY id` is byte order (UUIDv7 text:
--   creation order) whatever the database's locale;
-- - integers are BIGINT (the store reads them as i64); the serial ids are identity columns;
-- - JSON is TEXT (the store writes and reads text on both backends), checked by a cast to
--   json, which refuses malformed text with an error;
-- - the immutability of library versions is a trigger function.

CREATE TABLE libraries (
    id         TEXT COLLATE "C" NOT NULL PRIMARY KEY,
    name       TEXT   NOT NULL CHECK (length(name) BETWEEN 1 AND 200),
    version    TEXT   NOT NULL CHECK (length(version) BETWEEN 1 AND 100),
    body       TEXT   NOT NULL CHECK (body::json IS NOT NULL),
    created_at BIGINT NOT NULL,
    UNIQUE (name, version)
);

CREATE FUNCTION libraries_are_immutable() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
    RAISE EXCEPTION 'library versions are immutable' USING ERRCODE = 'check_violation';
END;
$$;

CREATE TRIGGER libraries_are_immutable BEFORE UPDATE ON libraries
    FOR EACH ROW EXECUTE FUNCTION libraries_are_immutable();

CREATE TABLE jobs (
    id         TEXT COLLATE "C" NOT NULL PRIMARY KEY,
    library_id TEXT COLLATE "C" NOT NULL REFERENCES libraries (id) ON DELETE RESTRICT,
    name       TEXT,
    scenario   TEXT   NOT NULL CHECK (scenario::json IS NOT NULL),
    limits     TEXT   NOT NULL CHECK (limits::json IS NOT NULL),
    created_at BIGINT NOT NULL
);

CREATE INDEX jobs_by_library ON jobs (library_id);

CREATE TABLE sessions (
    id          TEXT COLLATE "C" NOT NULL PRIMARY KEY,
    job_id      TEXT COLLATE "C" NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    stage       TEXT   NOT NULL,
    status      TEXT   NOT NULL,
    revision    BIGINT NOT NULL DEFAULT 0 CHECK (revision >= 0),
    iteration   BIGINT NOT NULL DEFAULT 0 CHECK (iteration >= 0),
    state       TEXT   NOT NULL CHECK (state::json IS NOT NULL),
    last_error  TEXT   CHECK (last_error IS NULL OR last_error::json IS NOT NULL),
    created_at  BIGINT NOT NULL,
    updated_at  BIGINT NOT NULL,
    summary     TEXT   NOT NULL DEFAULT '{}' CHECK (summary::json IS NOT NULL),
    lease_owner TEXT,
    lease_until BIGINT
);

CREATE INDEX sessions_by_job ON sessions (job_id);
CREATE INDEX sessions_by_status ON sessions (status);

CREATE TABLE iterations (
    session_id       TEXT COLLATE "C" NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    number           BIGINT NOT NULL CHECK (number >= 1),
    coarse_plan      TEXT   CHECK (coarse_plan IS NULL OR coarse_plan::json IS NOT NULL),
    domain_extended  TEXT,
    problem_extended TEXT,
    domain_standard  TEXT,
    problem_standard TEXT,
    planner_output   TEXT   CHECK (planner_output IS NULL OR planner_output::json IS NOT NULL),
    fine_plan        TEXT   CHECK (fine_plan IS NULL OR fine_plan::json IS NOT NULL),
    report           TEXT   CHECK (report IS NULL OR report::json IS NOT NULL),
    created_at       BIGINT NOT NULL,
    updated_at       BIGINT NOT NULL,
    PRIMARY KEY (session_id, number)
);

CREATE TABLE planning_runs (
    id               TEXT COLLATE "C" NOT NULL PRIMARY KEY,
    session_id       TEXT COLLATE "C" REFERENCES sessions (id) ON DELETE CASCADE,
    iteration        BIGINT,
    domain           TEXT   NOT NULL,
    problem          TEXT   NOT NULL,
    limits           TEXT   NOT NULL CHECK (limits::json IS NOT NULL),
    status           TEXT   NOT NULL CHECK (status IN ('queued', 'running', 'solved', 'unsolvable',
                                                       'no_plan', 'cancelled', 'error')),
    cancel_requested BIGINT NOT NULL DEFAULT 0 CHECK (cancel_requested IN (0, 1)),
    attempts         BIGINT NOT NULL DEFAULT 0 CHECK (attempts >= 0),
    progress         TEXT   CHECK (progress IS NULL OR progress::json IS NOT NULL),
    result           TEXT   CHECK (result IS NULL OR result::json IS NOT NULL),
    error            TEXT   CHECK (error IS NULL OR error::json IS NOT NULL),
    created_at       BIGINT NOT NULL,
    started_at       BIGINT,
    finished_at      BIGINT,
    updated_at       BIGINT NOT NULL,
    lease_owner      TEXT,
    lease_until      BIGINT,
    CHECK ((session_id IS NULL) = (iteration IS NULL))
);

CREATE INDEX planning_runs_by_status ON planning_runs (status);
CREATE INDEX planning_runs_by_session ON planning_runs (session_id) WHERE session_id IS NOT NULL;

CREATE TABLE events (
    id         BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    session_id TEXT COLLATE "C" REFERENCES sessions (id) ON DELETE CASCADE,
    run_id     TEXT COLLATE "C" REFERENCES planning_runs (id) ON DELETE CASCADE,
    seq        BIGINT NOT NULL CHECK (seq >= 1),
    kind       TEXT   NOT NULL,
    data       TEXT   NOT NULL CHECK (data::json IS NOT NULL),
    created_at BIGINT NOT NULL,
    CHECK ((session_id IS NULL) <> (run_id IS NULL))
);

CREATE UNIQUE INDEX events_by_session ON events (session_id, seq) WHERE session_id IS NOT NULL;
CREATE UNIQUE INDEX events_by_run ON events (run_id, seq) WHERE run_id IS NOT NULL;

CREATE TABLE session_comparisons (
    id         BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    session_id TEXT COLLATE "C" NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    revision   BIGINT NOT NULL CHECK (revision >= 0),
    rows_json  TEXT   NOT NULL CHECK (rows_json::json IS NOT NULL),
    created_at BIGINT NOT NULL
);

CREATE INDEX session_comparisons_by_session ON session_comparisons (session_id, id);

CREATE TABLE session_execution (
    id         BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    session_id TEXT COLLATE "C" NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    revision   BIGINT NOT NULL CHECK (revision >= 1),
    kind       TEXT   NOT NULL CHECK (kind IN ('signoff', 'telemetry')),
    iteration  BIGINT NOT NULL CHECK (iteration >= 0),
    sha256     TEXT   CHECK (sha256 IS NULL OR length(sha256) = 64),
    body       TEXT   NOT NULL CHECK (body::json IS NOT NULL),
    created_at BIGINT NOT NULL,
    CHECK ((kind = 'signoff') = (sha256 IS NOT NULL))
);

CREATE INDEX session_execution_by_session ON session_execution (session_id, kind, id);
