#!/usr/bin/env bash
# Installs what eddy needs from Debian 12's archive (skipping what is there)
# and configures + builds it in ./build (Release, Ninja).
#   scripts/setup.sh [extra cmake args...]
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libabsl-dev libglm-dev libgtest-dev libgmock-dev libbenchmark-dev libpng-dev
  # Highway: the SIMD kernels with run-time dispatch (server/field/simd.h).
  libhwy-dev
  # xxHash: the checksums of session checkpoints (server/store/).
  libxxhash-dev
  # TLS: eddyd checks its certificate files with OpenSSL (libgrpc-dev pulls
  # libssl-dev in too); the tests and the README make certificates with openssl.
  libssl-dev openssl
  # eddyd --metrics_listen: prometheus-cpp (its exposer serves /metrics with
  # civetweb); the metrics test parses the page with Python's prometheus_client,
  # and has Debian's Prometheus server scrape eddyd and run the Grafana
  # dashboard's queries (it starts its own on a free loopback port).
  prometheus-cpp-dev python3-prometheus-client python3-yaml prometheus
  # eddy-view: SDL2 window, OpenGL via Mesa (EGL surfaceless offscreen), and
  # Xvfb + xdotool for its windowed-mode test.
  libsdl2-dev libgl-dev libegl-dev libgl1-mesa-dri libegl-mesa0 libglx-mesa0 xvfb xdotool
  # eddy-web: Boost.Beast (header-only) for HTTP and WebSocket; its browser
  # tests run the page in headless Chromium through Selenium (Debian's
  # python3 module, so /usr/bin/python3 runs them).
  libboost-dev chromium chromium-driver python3-selenium
  # The Python client (client/python): its runtime modules, pytest for its
  # suite, pip and setuptools to install it; Debian's grpc_python_plugin
  # (protobuf-compiler-grpc, above) makes its stubs.
  python3-grpcio python3-protobuf python3-numpy python3-pytest python3-pip python3-setuptools
  # The files eddy writes for ParaView (.pvd/.vtp/.vti, .ply) are read back in
  # tests with VTK's own readers (PythonClient.CliFiles).
  python3-vtk9
)
scripts/install-packages.sh "${packages[@]}"

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build build -j"$(nproc)"
