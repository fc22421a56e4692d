#!/usr/bin/env bash
# The main job: set up (install, configure, build), start eddyd with a demo
# session and show it working from the client, then shut the server down.
# Pictures go to ./out/. EDDY_DEMO_PORT picks the port (default 50051).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh -DEDDY_BUILD_BENCH=OFF

port="${EDDY_DEMO_PORT:-50051}"
export EDDY_SERVER="127.0.0.1:${port}"
eddy=build/client/eddy
mkdir -p out

build/server/eddyd --listen="${EDDY_SERVER}" &
eddyd_pid=$!
trap 'kill -TERM "${eddyd_pid}" 2>/dev/null || true' EXIT
for _ in $(seq 50); do
  "${eddy}" --timeout 1 health >/dev/null 2>&1 && break
  sleep 0.1
done

step() { printf '\n\033[1m$ %s\033[0m\n' "$*"; "$@"; }

step "${eddy}" health
id=$("${eddy}" session create --particles 20000 --octaves 3)
echo "created session ${id}: 3D curl noise, 20000 particles, RK4"
step "${eddy}" session get "${id}"
step "${eddy}" watch "${id}" --frames 10 --max-particles 5000
step "${eddy}" render "${id}" --frames 180 --axis oblique --width 768 --out out/demo-trails.png
step "${eddy}" session step "${id}" --steps 100
step "${eddy}" lic --dimension 2 --frequency 0.5 --octaves 3 --sphere 0,0,0,0.6 \
  --width 384 --height 384 --color-by-speed --out out/demo-lic.png
step "${eddy}" converge --problem oscillator --laps 1.25 --steps 64,128,256,512,1024 \
  --plot out/demo-convergence.svg
step "${eddy}" session delete "${id}"

kill -TERM "${eddyd_pid}"
trap - EXIT
status=0
wait "${eddyd_pid}" || status=$?
echo "eddyd exited with status ${status}; pictures in out/"
exit "${status}"
