# docker/compose.yaml: the desliver service with its spool on a named
# volume, published on the host's loopback only.
# NOT RUN HERE: no Docker engine on the machines this was written on.
#   docker compose -f docker/compose.yaml up --build
services:
  desliver:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: desliver:latest
    ports:
      - "127.0.0.1:8080:8080"
    volumes:
      - spool:/var/lib/desliver/spool
    command:
      - --listen
      - 0.0.0.0:8080
      - --spool
      - /var/lib/desliver/spool
      - --openapi
      - /usr/share/desliver/openapi.yaml
      - --source-file
      - /usr/share/desliver/desliver-source.tar.gz
      - --workers
      - "2"
      - --job-time-limit
      - "600"
      - --job-memory-limit
      - 4G
      - --grace
      - "30"
      # With a token (every /v1/ request then needs it), add:
      #   - --token-file
      #   - /run/secrets/desliver_token
      # and the secret below.
    # More than --grace, so that running jobs can finish on `docker stop`.
    stop_grace_period: 40s
    restart: unless-stopped
    read_only: true
    security_opt:
      - no-new-privileges:true
    healthcheck:
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/healthz"]
      interval: 30s
      timeout: 3s
      retries: 3
      start_period: 5s
    # secrets:
    #   - desliver_token

volumes:
  spool: {}

# secrets:
#   desliver_token:
#     file: ./token.txt
