# syntax=docker/dockerfile:1
# hpom serve in a container. Build from the repository root:
#   docker build -f docker/Dockerfile -t hpom .
# or use docker/compose.yaml. The binary carries the migrations and the console.

FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY . .
# Cache the registry and target between builds (BuildKit); copy the binary out of the cache.
RUN --mount=type=cache,target=/usr/local/cargo/registry \
    --mount=type=cache,target=/src/target \
    cargo build --release --locked -p cli \
    && install -D -m 0755 target/release/hpom /out/hpom

FROM debian:bookworm-slim
RUN useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin hpom \
    && mkdir -p /data && chown hpom /data
COPY --from=build /out/hpom /usr/local/bin/hpom
USER hpom
WORKDIR /data
# Beyond loopback the server needs API keys: mount a file of ROLE:KEY lines and point
# HPOM_API_KEYS_FILE at it (compose.yaml does, as a secret).
ENV HPOM_DB=/data/hpom.db \
    HPOM_LISTEN=0.0.0.0:8080 \
    HPOM_LOG_FORMAT=json
VOLUME ["/data"]
EXPOSE 8080
# No curl in the image: bash speaks HTTP/1.0 to /healthz itself.
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
    CMD ["bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /healthz HTTP/1.0\\r\\n\\r\\n' >&3 && head -n 1 <&3 | grep -q ' 200 '"]
STOPSIGNAL SIGTERM
ENTRYPOINT ["hpom"]
CMD ["serve"]
