-- Option comparisons of a session (`POST /api/v1/sessions/{id}/compare`): the rows computed
-- at a revision of the session, kept with it (the newest is the one the console shows).
CREATE TABLE session_comparisons (
    id         INTEGER NOT NULL PRIMARY KEY,
    session_id TEXT    NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    revision   INTEGER NOT NULL CHECK (revision >= 0),
    rows_json  TEXT    NOT NULL CHECK (json_valid(rows_json)),
    created_at INTEGER NOT NULL
) STRICT;

CREATE INDEX session_comparisons_by_session ON session_comparisons (session_id, id);
