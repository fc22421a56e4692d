#!/usr/bin/env bash
# Sets up (installs, configures, builds) and runs the main job.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh -DEDDY_BUILD_BENCH=OFF
./build/server/eddy-demo --out docs/demo-lic.png
