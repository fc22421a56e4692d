# eddy: eddyd (the simulation server), eddy (the CLI, also the health check)
# and eddy-web (the browser gateway: `--entrypoint eddy-web`).
#
#   buildah bud --format docker -f deploy/Dockerfile -t eddy .     # or
#   docker build -f deploy/Dockerfile -t eddy .
#
# The context is the repository root (see /.dockerignore).

ARG DEBIAN=debian:bookworm-slim

# ---- build: the -dev packages of scripts/setup.sh (no test, bench or viewer ones)
FROM ${DEBIAN} AS build
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      build-essential cmake ninja-build pkg-config \
      libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler \
      libabsl-dev libglm-dev libpng-dev libhwy-dev libxxhash-dev \
      libboost-dev prometheus-cpp-dev \
 && rm -rf /var/lib/apt/lists/*
# prometheus-cpp-dev: eddyd --metrics_listen (with civetweb for its HTTP).
# libboost-dev: Boost.Beast for eddy-web, header-only, so nothing of Boost
# is needed at run time.
WORKDIR /src
COPY . .
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DEDDY_BUILD_TESTS=OFF -DEDDY_BUILD_BENCH=OFF -DEDDY_BUILD_VIEWER=OFF -DEDDY_BUILD_PYTHON=OFF \
 && cmake --build build --target eddyd eddy eddy-web -j"$(nproc)" \
 && mkdir -p /out \
 && for t in eddyd eddy eddy-web; do \
      cp "$(find build -type f -name "$t" -perm -u+x -print -quit)" /out/; \
    done \
 && strip /out/eddyd /out/eddy /out/eddy-web

# ---- runtime: only the shared libraries the three binaries link
FROM ${DEBIAN}
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libgrpc++1.51 libgrpc29 libprotobuf32 libabsl20220623 libpng16-16 libhwy1 libxxhash0 \
      libc-ares2 libre2-9 libssl3 \
      libprometheus-cpp-core1.0 libprometheus-cpp-pull1.0 libcivetweb1 \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin \
 && useradd --uid 10001 --user-group --no-create-home --home-dir /nonexistent \
      --shell /usr/sbin/nologin eddy
COPY --from=build /out/eddyd /out/eddy /out/eddy-web /usr/local/bin/
# Fail the build, not the first start, if a runtime library is missing.
RUN ! ldd /usr/local/bin/eddyd /usr/local/bin/eddy /usr/local/bin/eddy-web | grep "not found" \
 && eddyd --version >/dev/null \
 && eddy-web --help >/dev/null \
 && install -d -o 10001 -g 10001 -m 0750 /var/lib/eddy
# The state directory for durable sessions (eddyd --state_dir=/var/lib/eddy):
# mount a volume here (compose: a named volume; Kubernetes: the
# StatefulSet's volumeClaimTemplate), or sessions live only in memory.
USER 10001:10001
# 50051: eddyd (gRPC); 9464: eddyd's Prometheus metrics, with
# --metrics_listen=0.0.0.0:9464; 8080: eddy-web (HTTP and WebSocket), when
# run as `--entrypoint eddy-web` (compose.yaml, k8s/eddy-web.yaml).
EXPOSE 50051 9464 8080
STOPSIGNAL SIGTERM
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD ["eddy", "--server=localhost:50051", "--timeout=2", "health"]
# Exec form: eddyd is PID 1 and receives SIGTERM itself (health goes
# NOT_SERVING, in-flight calls get --shutdown_grace seconds, exit 0).
ENTRYPOINT ["eddyd"]
CMD ["--listen=0.0.0.0:50051"]
