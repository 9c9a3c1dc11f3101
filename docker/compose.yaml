# hpom serve with its SQLite database on a named volume.
#   printf 'admin:%s\n' "$(openssl rand -hex 24)" > docker/api-keys   # one ROLE:KEY a line
#   docker compose -f docker/compose.yaml up --build
# The console is then at http://127.0.0.1:8080/ (enter the key there).
#
# Profile `postgres`: PostgreSQL and two hpom servers sharing it (127.0.0.1:8081 and :8082;
# either takes any request, and the work of one that dies passes to the other):
#   export HPOM_PG_PASSWORD="$(openssl rand -hex 16)"
#   docker compose -f docker/compose.yaml --profile postgres up --build postgres hpom-a hpom-b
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

  postgres:
    profiles: ["postgres"]
    image: postgres:15-bookworm
    restart: unless-stopped
    environment:
      POSTGRES_USER: hpom
      POSTGRES_DB: hpom
      POSTGRES_PASSWORD: ${HPOM_PG_PASSWORD:?set HPOM_PG_PASSWORD}
    volumes:
      - hpom-pg:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "hpom", "-d", "hpom"]
      interval: 5s
      timeout: 3s
      retries: 10

  hpom-a: &pg-server
    profiles: ["postgres"]
    image: hpom:latest
    build:
      context: ..
      dockerfile: docker/Dockerfile
    restart: unless-stopped
    depends_on:
      postgres:
        condition: service_healthy
    ports:
      - "127.0.0.1:8081:8080"
    environment:
      HPOM_DB: postgres://hpom:${HPOM_PG_PASSWORD:?set HPOM_PG_PASSWORD}@postgres:5432/hpom
      HPOM_LISTEN: 0.0.0.0:8080
      HPOM_API_KEYS_FILE: /run/secrets/hpom_api_keys
      HPOM_LOG_FORMAT: json
      HPOM_LEASE_SECONDS: "15"
      RUST_LOG: info
    secrets:
      - hpom_api_keys
    stop_grace_period: 15s

  hpom-b:
    <<: *pg-server
    ports:
      - "127.0.0.1:8082:8080"

secrets:
  hpom_api_keys:
    file: ./api-keys

volumes:
  hpom-data:
  hpom-pg:
