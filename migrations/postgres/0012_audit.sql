-- As SQLite's 0012: the audit trail of every successful write, append-only, numbered in
-- the order it was recorded.
CREATE TABLE audit (
    seq        BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    at         BIGINT           NOT NULL,
    actor      TEXT             NOT NULL CHECK (length(actor) BETWEEN 1 AND 200),
    role       TEXT             NOT NULL,
    method     TEXT             NOT NULL,
    route      TEXT             NOT NULL,
    path       TEXT             NOT NULL,
    status     BIGINT           NOT NULL,
    what       TEXT             NOT NULL,
    resource   TEXT,
    session_id TEXT COLLATE "C",
    revision   BIGINT
);

CREATE INDEX audit_by_actor ON audit (actor, seq);
CREATE INDEX audit_by_session ON audit (session_id, seq);

CREATE FUNCTION audit_is_append_only() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
    RAISE EXCEPTION 'the audit trail is append-only' USING ERRCODE = 'check_violation';
END;
$$;

CREATE TRIGGER audit_is_append_only BEFORE UPDATE ON audit
    FOR EACH ROW EXECUTE FUNCTION audit_is_append_only();
