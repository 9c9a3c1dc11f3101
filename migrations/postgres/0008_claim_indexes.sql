-- The claim of a session's stage looks for the running session that has waited longest and
-- whose lease is free or has lapsed. With one index over every running session
-- (`sessions_to_claim`) that walked each session whose lease is held (under the load
-- benchmark most of them, since a worker keeps its lease through a round's stages) and, on
-- PostgreSQL, read each of their rows, because a claim locks the row it takes: 0.32 ms a
-- claim, and 1,951 buffers on a table whose rows were each updated a dozen times. Two
-- partial indexes let each half of the claim stop at its first row: the sessions without a
-- lease by age, and those with one by the lease's end.
DROP INDEX sessions_to_claim;
CREATE INDEX sessions_free_to_claim ON sessions (status, updated_at, id) WHERE lease_until IS NULL;
CREATE INDEX sessions_leased ON sessions (status, lease_until) WHERE lease_until IS NOT NULL;
