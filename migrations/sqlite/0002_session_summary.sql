-- The operator's view of a session's state, written with every transition, so that reading a
-- session (polled by consoles and scripts) does not read and parse its whole state, whose
-- iteration history grows with every iteration. What it holds is decided by the server
-- (`server::sessions::summary`): the state without `history`, `coarse`, `fine`, `problem`
-- and `iterand`, plus `has_fine_plan`. Rows stored before this migration get the same here.
ALTER TABLE sessions ADD COLUMN summary TEXT NOT NULL DEFAULT '{}' CHECK (json_valid(summary));

UPDATE sessions SET summary = json_set(
    json_remove(state, '$.history', '$.coarse', '$.fine', '$.problem', '$.iterand'),
    '$.has_fine_plan',
    json(CASE WHEN json_type(state, '$.fine') = 'object' THEN 'true' ELSE 'false' END)
);
