-- The part of a session's machine state that a transition seldom changes, the iterand (the
-- behaviors and instruction sequences the iteration plans: about 11 of a CE-4 state's 16 KB),
-- moves to a column of its own, which a transition writes only when it changes it (two of a
-- CE-4 session's eleven transitions do): the others no longer serialise, check and write it
-- again. The server puts it back into the state when it reads the whole state. No
-- `json_valid` check: every read parses it and reports a value that is not JSON.
ALTER TABLE session_states ADD COLUMN iterand TEXT NOT NULL DEFAULT 'null';

UPDATE session_states
SET iterand = state -> '$.iterand',
    state = json_remove(state, '$.iterand')
WHERE json_type(state, '$.iterand') IS NOT NULL;
