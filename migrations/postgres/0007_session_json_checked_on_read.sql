-- A session's JSON columns (its machine state, summary and last error) lose their `::json`
-- checks, as an iteration's did in 0004. PostgreSQL evaluates every CHECK of a row on every
-- UPDATE of it: each transition parsed the whole state again (16 KB for a CE-4 session,
-- 0.06 ms of a state update's 0.14 ms, measured on 200 stored states), and each transition,
-- claim and lease renewal parsed the summary (3.4 KB). The store writes these columns from
-- serde's output or its JSON type, and every read parses them again: a value that is not
-- JSON is reported as corrupt with the column named ("session state", "session summary",
-- "session error"). SQLite keeps its `json_valid` checks (dropping a constraint there
-- rebuilds the table).
ALTER TABLE session_states DROP CONSTRAINT session_states_state_check;

ALTER TABLE sessions
    DROP CONSTRAINT sessions_summary_check,
    DROP CONSTRAINT sessions_last_error_check;
