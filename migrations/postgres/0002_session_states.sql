-- The machine state in a table of its own (as SQLite's 0007): the session's row, which every
-- poll, claim and lease renewal reads or rewrites, stays small. Existing states move as they
-- are.
CREATE TABLE session_states (
    session_id TEXT COLLATE "C" NOT NULL PRIMARY KEY REFERENCES sessions (id) ON DELETE CASCADE,
    state      TEXT NOT NULL CHECK (state::json IS NOT NULL)
);

INSERT INTO session_states (session_id, state) SELECT id, state FROM sessions;

ALTER TABLE sessions DROP COLUMN state;

-- What the claim loop asks: running sessions whose lease is free, oldest first.
CREATE INDEX sessions_to_claim ON sessions (status, updated_at, id) INCLUDE (lease_until, revision);
