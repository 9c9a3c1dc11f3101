-- The execution loop after acceptance: each sign-off of a session's command sequence and
-- each telemetry report with its reconciliation, written in the transaction of the
-- transition that recorded it (`revision` is the session's revision after it). The machine
-- state keeps them too; this is the log to query without reading the state.
CREATE TABLE session_execution (
    id         INTEGER NOT NULL PRIMARY KEY,
    session_id TEXT    NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    revision   INTEGER NOT NULL CHECK (revision >= 1),
    kind       TEXT    NOT NULL CHECK (kind IN ('signoff', 'telemetry')),
    iteration  INTEGER NOT NULL CHECK (iteration >= 0),
    sha256     TEXT    CHECK (sha256 IS NULL OR length(sha256) = 64),
    body       TEXT    NOT NULL CHECK (json_valid(body)),
    created_at INTEGER NOT NULL,
    CHECK ((kind = 'signoff') = (sha256 IS NOT NULL))
) STRICT;

CREATE INDEX session_execution_by_session ON session_execution (session_id, kind, id);
