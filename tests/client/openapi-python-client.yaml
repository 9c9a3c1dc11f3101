# openapi-python-client's configuration for crates/server/tests/api/generated_client.rs.
# The one line beyond naming: the terrain upload's body is `image/tiff` (the server answers
# 415 to anything else), a media type the generator does not know; it sends bytes of a type it
# is told to treat as `application/octet-stream` with the document's own Content-Type.
# No post hooks: the generated code is run as generated (ruff is not needed).
project_name_override: hpom-client
package_name_override: hpom_client
post_hooks: []
content_type_overrides:
  image/tiff: application/octet-stream
