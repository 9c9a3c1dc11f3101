-- As SQLite's 0010: the iterand of a session's machine state moves to a column of its own,
-- written only by the transitions that change it and put back into the state when the whole
-- state is read. Checked on read, like the state (0007).
ALTER TABLE session_states ADD COLUMN iterand TEXT NOT NULL DEFAULT 'null';

UPDATE session_states
SET iterand = (state::json -> 'iterand')::text,
    state = (state::jsonb - 'iterand')::text
WHERE state::json -> 'iterand' IS NOT NULL;
