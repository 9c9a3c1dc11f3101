-- `sessions_by_status` goes: `sessions_to_claim` (migration of the session states) begins with
-- the status and answers every lookup by status, and each index on `sessions` is one more
-- write on each of the row's updates (every transition, claim and lease renewal).
DROP INDEX sessions_by_status;
