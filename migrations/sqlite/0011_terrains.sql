-- Terrains: GeoTIFF rasters uploaded to the service (`POST /api/v1/terrains`), a digital
-- elevation model (`dem`) or a hazard mask (`hazards`), that a job's scenario names as
-- `terrain:ID`. The bytes are kept exactly as uploaded, with what decoding them found
-- (size in cells, cell size, bounds in the site frame: x east, y north, metres) so that the
-- metadata is read without decoding. One row per (kind, SHA-256 of the bytes): the same
-- bytes uploaded again as the same kind are the stored row. Immutable once stored.
CREATE TABLE terrains (
    id           TEXT    NOT NULL PRIMARY KEY,
    kind         TEXT    NOT NULL CHECK (kind IN ('dem', 'hazards')),
    created_at   INTEGER NOT NULL,
    sha256       TEXT    NOT NULL CHECK (length(sha256) = 64),
    byte_length  INTEGER NOT NULL CHECK (byte_length >= 0),
    width        INTEGER NOT NULL CHECK (width > 0),
    height       INTEGER NOT NULL CHECK (height > 0),
    resolution_m REAL    NOT NULL CHECK (resolution_m > 0),
    min_x        REAL    NOT NULL,
    min_y        REAL    NOT NULL,
    max_x        REAL    NOT NULL,
    max_y        REAL    NOT NULL,
    data         BLOB    NOT NULL CHECK (length(data) = byte_length),
    UNIQUE (kind, sha256)
) STRICT;

CREATE TRIGGER terrains_are_immutable BEFORE UPDATE ON terrains
BEGIN
    SELECT RAISE(ABORT, 'terrains are immutable');
END;
