# debrisd in a container. Multi-stage: built on Debian 12, run on Debian 12 slim with only the
# runtime libraries, as a non-root user, the data directory a volume.
#   podman build -f deploy/Dockerfile -t debris .        (from the repository root)
#   podman run -v debris-data:/var/lib/debris -v ./tls:/etc/debris/tls:ro \
#              -v ./tokens:/etc/debris/tokens:ro -p 50051:50051 debris
# The public port is TLS (a non-loopback address needs it): mount tls.crt and tls.key under
# /etc/debris/tls and the tokens file at /etc/debris/tokens. The health check asks the gRPC
# health service on the plain loopback port 50052, inside the container only.
# deploy/check_image.sh (a CTest) checks that the runtime stage's packages hold every library
# the binaries load and that the binary starts with this command line.

FROM debian:12 AS build
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      build-essential cmake ninja-build pkg-config \
      libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler \
      libhdf5-dev libeigen3-dev libsqlite3-dev libcli11-dev libspdlog-dev libssl-dev \
 && rm -rf /var/lib/apt/lists/*
COPY . /src
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DDEBRIS_BUILD_TESTS=OFF -DDEBRIS_BUILD_BENCH=OFF \
 && cmake --build /build --target debrisd debris_cli

FROM debian:12-slim
# runtime-packages: libgrpc++1.51 libprotobuf32 libhdf5-103-1 libsqlite3-0 libspdlog1.10 libfmt9 libgomp1 libssl3
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libhdf5-103-1 libsqlite3-0 libspdlog1.10 libfmt9 libgomp1 libssl3 \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --home-dir /var/lib/debris --shell /usr/sbin/nologin debris \
 && mkdir -p /var/lib/debris /etc/debris/tls \
 && chown debris:debris /var/lib/debris
COPY --from=build /build/debrisd /build/debris /usr/local/bin/
USER debris
VOLUME /var/lib/debris
EXPOSE 50051 9464
HEALTHCHECK --interval=30s --timeout=5s --start-period=10s \
  CMD ["debris", "--server", "127.0.0.1:50052", "health"]
ENTRYPOINT ["debrisd", "--data", "/var/lib/debris", "--local-listen", "127.0.0.1:50052"]
CMD ["--listen", "0.0.0.0:50051", "--tls-cert", "/etc/debris/tls/tls.crt", "--tls-key", "/etc/debris/tls/tls.key", "--tokens", "/etc/debris/tokens", "--metrics-listen", "0.0.0.0:9464", "--log-format", "json"]
