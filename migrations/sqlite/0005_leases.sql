-- Leases for work claiming (several servers may share a database): a planning run or a
-- session in an automatic stage is worked on by the server whose `lease_owner` it holds until
-- `lease_until` (unix ms); the server renews the lease while it works, and a lease past its
-- time may be taken by any server. NULL: nobody holds it.
ALTER TABLE planning_runs ADD COLUMN lease_owner TEXT;
ALTER TABLE planning_runs ADD COLUMN lease_until INTEGER;
ALTER TABLE sessions ADD COLUMN lease_owner TEXT;
ALTER TABLE sessions ADD COLUMN lease_until INTEGER;
