-- The hpom service's first schema (crates/store applies it at start-up).
--
-- Conventions: ids are UUIDv7 text (time-ordered, so `ORDER BY id` is creation order and
-- pagination is keyset on the id); times are unix milliseconds (INTEGER); JSON documents are
-- TEXT checked with json_valid(); every table is STRICT.

-- HPOM domain libraries. A (name, version) pair is immutable once stored.
CREATE TABLE libraries (
    id         TEXT    NOT NULL PRIMARY KEY,
    name       TEXT    NOT NULL CHECK (length(name) BETWEEN 1 AND 200),
    version    TEXT    NOT NULL CHECK (length(version) BETWEEN 1 AND 100),
    body       TEXT    NOT NULL CHECK (json_valid(body)),
    created_at INTEGER NOT NULL,
    UNIQUE (name, version)
) STRICT;

CREATE TRIGGER libraries_are_immutable BEFORE UPDATE ON libraries
BEGIN
    SELECT RAISE(ABORT, 'library versions are immutable');
END;

-- Jobs: a scenario over one library version, with planner limits.
CREATE TABLE jobs (
    id         TEXT    NOT NULL PRIMARY KEY,
    library_id TEXT    NOT NULL REFERENCES libraries (id) ON DELETE RESTRICT,
    name       TEXT,
    scenario   TEXT    NOT NULL CHECK (json_valid(scenario)),
    limits     TEXT    NOT NULL CHECK (json_valid(limits)),
    created_at INTEGER NOT NULL
) STRICT;

CREATE INDEX jobs_by_library ON jobs (library_id);

-- HITL sessions of a job: the state machine's persisted state. `revision` grows by one with
-- every committed transition (optimistic concurrency between operators).
CREATE TABLE sessions (
    id         TEXT    NOT NULL PRIMARY KEY,
    job_id     TEXT    NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    stage      TEXT    NOT NULL,
    status     TEXT    NOT NULL,
    revision   INTEGER NOT NULL DEFAULT 0 CHECK (revision >= 0),
    iteration  INTEGER NOT NULL DEFAULT 0 CHECK (iteration >= 0),
    state      TEXT    NOT NULL CHECK (json_valid(state)),
    last_error TEXT    CHECK (last_error IS NULL OR json_valid(last_error)),
    created_at INTEGER NOT NULL,
    updated_at INTEGER NOT NULL
) STRICT;

CREATE INDEX sessions_by_job ON sessions (job_id);
CREATE INDEX sessions_by_status ON sessions (status);

-- Iterations of a session and their artifacts, filled stage by stage (NULL: not made yet).
CREATE TABLE iterations (
    session_id       TEXT    NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    number           INTEGER NOT NULL CHECK (number >= 1),
    coarse_plan      TEXT    CHECK (coarse_plan IS NULL OR json_valid(coarse_plan)),
    domain_extended  TEXT,
    problem_extended TEXT,
    domain_standard  TEXT,
    problem_standard TEXT,
    planner_output   TEXT    CHECK (planner_output IS NULL OR json_valid(planner_output)),
    fine_plan        TEXT    CHECK (fine_plan IS NULL OR json_valid(fine_plan)),
    report           TEXT    CHECK (report IS NULL OR json_valid(report)),
    created_at       INTEGER NOT NULL,
    updated_at       INTEGER NOT NULL,
    PRIMARY KEY (session_id, number)
) STRICT;

-- Planning runs: one solve of a PDDL domain and problem, queued for the worker pool. Direct
-- planning (POST /api/v1/plan) has no session; a session's solving stage will link its run.
CREATE TABLE planning_runs (
    id               TEXT    NOT NULL PRIMARY KEY,
    session_id       TEXT    REFERENCES sessions (id) ON DELETE CASCADE,
    iteration        INTEGER,
    domain           TEXT    NOT NULL,
    problem          TEXT    NOT NULL,
    limits           TEXT    NOT NULL CHECK (json_valid(limits)),
    status           TEXT    NOT NULL CHECK (status IN ('queued', 'running', 'solved', 'unsolvable',
                                                        'no_plan', 'cancelled', 'error')),
    cancel_requested INTEGER NOT NULL DEFAULT 0 CHECK (cancel_requested IN (0, 1)),
    attempts         INTEGER NOT NULL DEFAULT 0 CHECK (attempts >= 0),
    progress         TEXT    CHECK (progress IS NULL OR json_valid(progress)),
    result           TEXT    CHECK (result IS NULL OR json_valid(result)),
    error            TEXT    CHECK (error IS NULL OR json_valid(error)),
    created_at       INTEGER NOT NULL,
    started_at       INTEGER,
    finished_at      INTEGER,
    updated_at       INTEGER NOT NULL,
    CHECK ((session_id IS NULL) = (iteration IS NULL))
) STRICT;

CREATE INDEX planning_runs_by_status ON planning_runs (status);
CREATE INDEX planning_runs_by_session ON planning_runs (session_id) WHERE session_id IS NOT NULL;

-- Events of one stream (a session or a planning run), numbered 1, 2, 3... per stream: the
-- number is the SSE event id, so a client resumes with Last-Event-ID.
CREATE TABLE events (
    id         INTEGER NOT NULL PRIMARY KEY,
    session_id TEXT    REFERENCES sessions (id) ON DELETE CASCADE,
    run_id     TEXT    REFERENCES planning_runs (id) ON DELETE CASCADE,
    seq        INTEGER NOT NULL CHECK (seq >= 1),
    kind       TEXT    NOT NULL,
    data       TEXT    NOT NULL CHECK (json_valid(data)),
    created_at INTEGER NOT NULL,
    CHECK ((session_id IS NULL) <> (run_id IS NULL))
) STRICT;

CREATE UNIQUE INDEX events_by_session ON events (session_id, seq) WHERE session_id IS NOT NULL;
CREATE UNIQUE INDEX events_by_run ON events (run_id, seq) WHERE run_id IS NOT NULL;
