-- The machine state gets a table of its own, so that the session's row stays small.
--
-- SQLite stores a row's columns in order, a large value on a chain of overflow pages, and
-- reading a column that comes after it walks the whole chain. `summary` (0002), `lease_owner`
-- and `lease_until` (0005), `last_error`, `created_at` and `updated_at` all come after
-- `state`, so every poll of a session (`GET /api/v1/sessions/{id}`), every claim of work
-- (which scans the running sessions' `lease_until` and `updated_at`) read the whole state,
-- and every lease claim or renewal rewrote it. Here the state is still stored once, in
-- `session_states`, written with the session's row in each transition's transaction.
CREATE TABLE session_states (
    session_id TEXT NOT NULL PRIMARY KEY REFERENCES sessions (id) ON DELETE CASCADE,
    state      TEXT NOT NULL CHECK (json_valid(state))
) STRICT;

INSERT INTO session_states (session_id, state) SELECT id, state FROM sessions;

-- Rewrites the table without the column (no row is deleted: nothing cascades).
ALTER TABLE sessions DROP COLUMN state;

-- What the claim loop asks (`store::claims`: running sessions whose lease is free, oldest
-- first), answered from the index alone.
CREATE INDEX sessions_to_claim ON sessions (status, updated_at, id, lease_until, revision);
