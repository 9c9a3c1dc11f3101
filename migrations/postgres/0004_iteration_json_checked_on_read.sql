-- The JSON checks on an iteration's coarse plan, planner output, fine plan and report go.
-- PostgreSQL evaluates every CHECK constraint of a row on every UPDATE of it, whichever
-- columns change, and an iteration's row is updated once per stage that adds an artifact:
-- each upsert decompressed and parsed all of the row's JSON again (about 50 KB for a CE-4
-- iteration: 0.25 ms of the upsert's 0.28 ms, the largest single cost of PostgreSQL's work
-- under the load benchmark). What these columns hold is JSON by construction (the store
-- writes them from `store::JsonText`, text that serde wrote or checked) and is checked again
-- where it is read: every read parses it, and a value that is not JSON is reported as corrupt
-- with the column named. The session state keeps its check: it is rewritten whole on every
-- transition, so its check parses each value once, when it is written.
-- SQLite keeps its `json_valid` checks (dropping a constraint there rebuilds the table).
ALTER TABLE iterations
    DROP CONSTRAINT iterations_coarse_plan_check,
    DROP CONSTRAINT iterations_planner_output_check,
    DROP CONSTRAINT iterations_fine_plan_check,
    DROP CONSTRAINT iterations_report_check;
