# The daemon and its data volume: `podman compose -f deploy/compose.yaml up` (or docker
# compose) from the repository root. Put tls.crt and tls.key in deploy/tls/ and the tokens file
# at deploy/tokens first (README, "Deployment").
services:
  debrisd:
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    image: debris:latest
    restart: unless-stopped
    ports:
      - "50051:50051"          # the API, TLS
      - "127.0.0.1:9464:9464"  # Prometheus metrics, this host only
    volumes:
      - debris-data:/var/lib/debris
      - ./tls:/etc/debris/tls:ro
      - ./tokens:/etc/debris/tokens:ro
    stop_signal: SIGTERM
    stop_grace_period: 30s
volumes:
  debris-data:
