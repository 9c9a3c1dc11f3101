-- The audit trail: every write the API answered with success, in the order it was
-- recorded, with who made it (the API key holder's name; `local` without keys), what it
-- was, what it touched and, for a session, the revision it produced. Append-only.
CREATE TABLE audit (
    seq        INTEGER NOT NULL PRIMARY KEY AUTOINCREMENT,
    at         INTEGER NOT NULL,
    actor      TEXT    NOT NULL CHECK (length(actor) BETWEEN 1 AND 200),
    role       TEXT    NOT NULL,
    method     TEXT    NOT NULL,
    route      TEXT    NOT NULL,
    path       TEXT    NOT NULL,
    status     INTEGER NOT NULL,
    what       TEXT    NOT NULL,
    resource   TEXT,
    session_id TEXT,
    revision   INTEGER
) STRICT;

CREATE INDEX audit_by_actor ON audit (actor, seq);
CREATE INDEX audit_by_session ON audit (session_id, seq);

CREATE TRIGGER audit_is_append_only BEFORE UPDATE ON audit
BEGIN
    SELECT RAISE(ABORT, 'the audit trail is append-only');
END;
