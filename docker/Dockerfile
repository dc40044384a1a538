# docker/Dockerfile: the desliver HTTP service on Debian 12 (bookworm).
#
# NOT BUILT OR RUN HERE: the machines this was written on have no Docker
# engine. The recipe uses exactly the Debian packages that `make deps`
# installs (DEB_PKGS in the Makefile) for the build, and their run-time
# libraries for the image.
#
#   docker build -f docker/Dockerfile -t desliver .       # from the repo root
#   docker run -p 127.0.0.1:8080:8080 \
#       -v desliver-spool:/var/lib/desliver/spool desliver
#
# or `docker compose -f docker/compose.yaml up`.

# ---- build stage: compile, and pack the corresponding source (AGPL) ----
FROM debian:bookworm AS build
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      build-essential pkg-config libmicrohttpd-dev libcjson-dev \
      libtet1.5-dev libgmp-dev curl \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# A fresh tree: whatever build output the context carried is dropped.
RUN rm -rf build build-asan build-tsan bin \
 && tar --exclude=./.git -czf /desliver-source.tar.gz . \
 && make all

# ---- run stage: the binary, its libraries, a non-root user ----
FROM debian:bookworm-slim
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libmicrohttpd12 libcjson1 curl ca-certificates \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --user-group --home-dir /var/lib/desliver \
      --shell /usr/sbin/nologin desliver \
 && mkdir -p /var/lib/desliver/spool /usr/share/desliver \
 && chown -R desliver:desliver /var/lib/desliver
COPY --from=build /src/build/bin/desliver /usr/local/bin/desliver
COPY --from=build /src/api/openapi.yaml /usr/share/desliver/openapi.yaml
COPY --from=build /desliver-source.tar.gz \
     /usr/share/desliver/desliver-source.tar.gz

USER desliver
WORKDIR /var/lib/desliver
# Jobs, inputs and results: keep them across container restarts.
VOLUME ["/var/lib/desliver/spool"]
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=3s --start-period=5s --retries=3 \
    CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
# SIGTERM drains: running jobs get --grace seconds (compose waits longer).
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/desliver", "serve"]
# Inside the container the daemon must listen on all interfaces for the
# port mapping to reach it; publish it on the host's loopback (as compose
# does) unless it should be reachable from elsewhere.
CMD ["--listen", "0.0.0.0:8080", \
     "--spool", "/var/lib/desliver/spool", \
     "--openapi", "/usr/share/desliver/openapi.yaml", \
     "--source-file", "/usr/share/desliver/desliver-source.tar.gz", \
     "--grace", "30"]
