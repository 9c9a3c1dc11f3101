-- As SQLite's 0011 (numbered as it is, so that both name the same change): the uploaded
-- GeoTIFF terrains, a DEM or a hazard mask, with their metadata and their bytes (BYTEA),
-- one row per (kind, SHA-256), immutable once stored.
CREATE TABLE terrains (
    id           TEXT COLLATE "C" NOT NULL PRIMARY KEY,
    kind         TEXT             NOT NULL CHECK (kind IN ('dem', 'hazards')),
    created_at   BIGINT           NOT NULL,
    sha256       TEXT             NOT NULL CHECK (length(sha256) = 64),
    byte_length  BIGINT           NOT NULL CHECK (byte_length >= 0),
    width        BIGINT           NOT NULL CHECK (width > 0),
    height       BIGINT           NOT NULL CHECK (height > 0),
    resolution_m DOUBLE PRECISION NOT NULL CHECK (resolution_m > 0),
    min_x        DOUBLE PRECISION NOT NULL,
    min_y        DOUBLE PRECISION NOT NULL,
    max_x        DOUBLE PRECISION NOT NULL,
    max_y        DOUBLE PRECISION NOT NULL,
    data         BYTEA            NOT NULL CHECK (octet_length(data) = byte_length),
    UNIQUE (kind, sha256)
);

CREATE FUNCTION terrains_are_immutable() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
    RAISE EXCEPTION 'terrains are immutable' USING ERRCODE = 'check_violation';
END;
$$;

CREATE TRIGGER terrains_are_immutable BEFORE UPDATE ON terrains
    FOR EACH ROW EXECUTE FUNCTION terrains_are_immutable();
