# hpom serve with its SQLite database on a named volume.
#   printf 'admin:%s\n' "$(openssl rand -hex 24)" > docker/api-keys   # one ROLE:KEY a line
#   docker compose -f docker/compose.yaml up --build
# The console is then at http://127.0.0.1:8080/ (enter the key there).
services:
  hpom:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: hpom:latest
    restart: unless-stopped
    ports:
      - "127.0.0.1:8080:8080"
    environment:
      HPOM_DB: /data/hpom.db
      HPOM_LISTEN: 0.0.0.0:8080
      HPOM_API_KEYS_FILE: /run/secrets/hpom_api_keys
      HPOM_LOG_FORMAT: json
      RUST_LOG: info
    secrets:
      - hpom_api_keys
    volumes:
      - hpom-data:/data
    stop_grace_period: 15s

secrets:
  hpom_api_keys:
    file: ./api-keys

volumes:
  hpom-data:
