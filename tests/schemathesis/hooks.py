# Schemathesis hooks for `crates/server/tests/api/schemathesis.rs` (loaded through
# SCHEMATHESIS_HOOKS). Schemathesis has no serializer of its own for `image/tiff`, the body of
# create_terrain (a GeoTIFF file: `type: string, format: binary`), and would refuse to test
# the operation; its bytes go on the wire as they are, like `application/octet-stream`.
import schemathesis

schemathesis.serializer.alias("image/tiff", "application/octet-stream")
