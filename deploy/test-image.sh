#!/usr/bin/env bash
# deploy/test-image.sh: build the real image (deploy/Dockerfile) and run it,
# without a Docker daemon. CI runs it after the test suite (.ci/run).
#
#   1. apt-get install mmdebstrap buildah (if missing);
#   2. a Debian 12 base made by mmdebstrap (the tarball is cached in
#      $EDDY_CI_CACHE, default /var/cache/eddy-ci, and remade after 7 days),
#      imported with buildah and tagged debian:bookworm-slim (unless an image
#      of that name is already in local storage: then that one is used);
#   3. buildah bud --pull=never --isolation chroot --format docker;
#   4. eddyd from the image (buildah run --isolation chroot --network host,
#      as the image's non-root user) on 127.0.0.1:<free port>; from the host,
#      with the host-built CLI: `eddy health` is SERVING, a session is created
#      (its id names the replica), a few frames are watched and counted in
#      its /metrics (--metrics_listen); the image's own
#      CLI (the HEALTHCHECK command) answers too; then SIGTERM with a stream
#      open: eddyd must exit 0 within --shutdown_grace (plus slack);
#      the image's eddy-web in front of it serves its page and a JSON
#      endpoint to the host, and exits 0 on SIGTERM;
#   5. the state volume: eddyd runs with --state_dir on a host directory
#      mounted at /var/lib/eddy; a second container run on the same volume
#      restores the session at the step of its final checkpoint.
#   Everything it creates (containers, images, tags) is removed on exit; only
#   the cached base tarball stays. Every wait is bounded.
#
# Env: EDDY_CLI (host CLI; default build/client/eddy, built if missing),
#      EDDY_CI_CACHE, EDDY_BUILD_TIMEOUT (seconds, default 3000).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

if [ "$(id -u)" -ne 0 ]; then
  exec sudo --preserve-env=EDDY_CLI,EDDY_CI_CACHE,EDDY_BUILD_TIMEOUT "$0" "$@"
fi

t_start=$(date +%s)
phase_start=$t_start
log() { echo "test-image: $*" >&2; }
phase() { # phase NAME: log the time the previous phase took
  local now; now=$(date +%s)
  log "[$((now - phase_start))s] $1"
  phase_start=$now
}
fail() { log "FAIL: $*"; exit 1; }

cache=${EDDY_CI_CACHE:-/var/cache/eddy-ci}
build_timeout=${EDDY_BUILD_TIMEOUT:-3000}
grace=3                                   # eddyd --shutdown_grace (seconds)
tag=ci-$$-$(date +%s)
image=localhost/eddy:$tag
base_image=localhost/eddy-ci-base:$tag
replica=eddyci$$                          # unique: also finds the eddyd pid
work=$(mktemp -d /tmp/eddy-test-image.XXXXXX)

# ---- cleanup (containers, images, tags we made; never the cached tarball)
base_ctr="" run_ctr="" run_pid="" server_pid="" watch_pid="" web_pid="" tagged_base=0
images_before=""
cleanup() {
  local rc=$?
  set +e
  [ -n "$watch_pid" ] && kill "$watch_pid" 2>/dev/null
  [ -n "$web_pid" ] && kill "$web_pid" 2>/dev/null
  [ -n "$server_pid" ] && kill -KILL "$server_pid" 2>/dev/null
  if [ -n "$run_pid" ] && kill -0 "$run_pid" 2>/dev/null; then
    kill "$run_pid" 2>/dev/null
    timeout 10 tail --pid="$run_pid" -f /dev/null
    kill -KILL "$run_pid" 2>/dev/null
  fi
  [ -n "$run_ctr" ] && buildah rm "$run_ctr" >/dev/null 2>&1
  [ -n "$base_ctr" ] && buildah rm "$base_ctr" >/dev/null 2>&1
  buildah rmi -f "$image" >/dev/null 2>&1
  if [ "$tagged_base" = 1 ]; then
    buildah rmi debian:bookworm-slim >/dev/null 2>&1
    buildah rmi -f "$base_image" >/dev/null 2>&1
  fi
  # Intermediate stage images left by bud (new, untagged ones only).
  if [ -n "$images_before" ]; then
    local id
    for id in $(buildah images --all --noheading --no-trunc --format '{{.ID}}' 2>/dev/null); do
      grep -qx "$id" <<<"$images_before" && continue
      buildah rmi -f "$id" >/dev/null 2>&1
    done
  fi
  rm -rf "$work"
  log "total $(( $(date +%s) - t_start ))s, exit $rc"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# ---- 1. tools
timeout 1500 "$root/scripts/install-packages.sh" mmdebstrap buildah >/dev/null
command -v python3 >/dev/null || fail "python3 missing (mmdebstrap depends on it)"

# The host CLI (built by scripts/test.sh into ./build).
cli=${EDDY_CLI:-$root/build/client/eddy}
if [ ! -x "$cli" ]; then
  [ -f build/build.ninja ] || fail "no $cli and no ./build (run scripts/setup.sh first)"
  log "building the host CLI (cmake --build build --target eddy)"
  timeout 1800 nice -n 10 cmake --build build --target eddy -j"$(nproc)" >/dev/null
fi
[ -x "$cli" ] || fail "no host CLI at $cli"
phase "tools ready (host CLI $cli)"

images_before=$(buildah images --all --noheading --no-trunc --format '{{.ID}}' 2>/dev/null || true)

# ---- 2. base image
if buildah inspect --type image debian:bookworm-slim >/dev/null 2>&1; then
  log "using the debian:bookworm-slim already in local storage"
else
  mkdir -p "$cache"
  tarball=$cache/bookworm-minbase.tar
  (
    flock -w 1200 9 || fail "could not lock $cache"
    if [ ! -f "$tarball" ] || [ ! -s "$tarball" ] || [ -n "$(find "$tarball" -mtime +7)" ]; then
      rm -rf "$tarball" "$cache/.partial.tar"
      log "mmdebstrap: making $tarball"
      # Like the official slim image: no man pages, docs (but copyrights) or
      # locales; these dpkg excludes stay in the image for later installs.
      # The merged-usr hook sets up /bin -> usr/bin itself, so neither
      # usrmerge nor perl lands in the image (78 MB instead of 127 MB).
      timeout 1200 nice -n 10 mmdebstrap --variant=minbase --quiet \
        --hook-dir=/usr/share/mmdebstrap/hooks/merged-usr \
        --dpkgopt='path-exclude=/usr/share/man/*' \
        --dpkgopt='path-exclude=/usr/share/doc/*' \
        --dpkgopt='path-include=/usr/share/doc/*/copyright' \
        --dpkgopt='path-exclude=/usr/share/locale/*' \
        --dpkgopt='path-exclude=/usr/share/info/*' \
        bookworm "$cache/.partial.tar" \
        "deb http://deb.debian.org/debian bookworm main" \
        "deb http://deb.debian.org/debian bookworm-updates main" \
        "deb http://deb.debian.org/debian-security bookworm-security main" \
        >"$work/mmdebstrap.log" 2>&1 || { tail -n 40 "$work/mmdebstrap.log" >&2; exit 1; }
      mv "$cache/.partial.tar" "$tarball"   # (the .tar suffix picks the format)
    else
      log "cached base $tarball"
    fi
  ) 9>"$cache/lock"
  base_ctr=$(buildah from scratch)
  tagged_base=1
  timeout 600 buildah add --quiet "$base_ctr" "$tarball" / >/dev/null
  buildah config --cmd '["bash"]' "$base_ctr"
  timeout 600 buildah commit --quiet --rm "$base_ctr" "$base_image" >/dev/null
  base_ctr=""
  buildah tag "$base_image" debian:bookworm-slim
fi
phase "base image ready"

# ---- 3. the real Dockerfile
log "buildah bud -f deploy/Dockerfile (log: $work/bud.log)"
if ! timeout "$build_timeout" nice -n 10 buildah bud --pull=never --isolation chroot \
       --format docker -f deploy/Dockerfile -t "$image" . \
       >"$work/bud.log" 2>&1; then
  tail -n 60 "$work/bud.log" >&2
  fail "image build failed"
fi
size=$(buildah images --format '{{.Size}}' "$image")
phase "image built: $image, size $size"

buildah inspect --type image "$image" >"$work/inspect.json"
python3 - "$work/inspect.json" <<'EOF' || fail "image config"
import json, sys
c = json.load(open(sys.argv[1]))["Docker"]["config"]
checks = {
    "non-root user": c.get("User") not in (None, "", "root", "0", "0:0"),
    "ENTRYPOINT [eddyd]": c.get("Entrypoint") == ["eddyd"],
    "EXPOSE 50051": bool({"50051", "50051/tcp"} & set(c.get("ExposedPorts") or {})),
    "EXPOSE 8080 (eddy-web)": bool({"8080", "8080/tcp"} & set(c.get("ExposedPorts") or {})),
    "STOPSIGNAL SIGTERM": c.get("StopSignal") == "SIGTERM",
    "HEALTHCHECK eddy health": "health" in " ".join((c.get("Healthcheck") or {}).get("Test") or []),
}
for name, ok in checks.items():
    print(f"test-image:   {'ok ' if ok else 'BAD'} {name}", file=sys.stderr)
sys.exit(0 if all(checks.values()) else 1)
EOF

# ---- 4. run it and talk to it from the host
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
server=127.0.0.1:$port
metrics_port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
run_ctr=$(buildah from --pull-never --name "eddy-test-$tag" "$image")
# The state volume, as a Kubernetes PersistentVolume or a compose volume:
# a host directory owned by the image's user, mounted at /var/lib/eddy.
state=$work/state
install -d -o 10001 -g 10001 -m 0750 "$state"

eddy() { timeout 60 "$cli" --server="$server" "$@"; }
# start_eddyd LOG: eddyd from the image on the state volume, in the
# background; sets run_pid and server_pid and waits until it is SERVING.
start_eddyd() {
  local eddyd_log=$1
  timeout $((grace + 300)) buildah run --isolation chroot --network host \
    --volume "$state:/var/lib/eddy" "$run_ctr" -- \
    eddyd --listen="$server" --replica="$replica" --shutdown_grace="$grace" --threads=2 \
    --state_dir=/var/lib/eddy --metrics_listen=127.0.0.1:"$metrics_port" \
    </dev/null >"$eddyd_log" 2>&1 &
  run_pid=$!
  server_pid=""
  for _ in $(seq 150); do      # <= 30 s
    server_pid=$(pgrep -f -- "^[^ ]*eddyd --listen=$server --replica=$replica" | head -n1 || true)
    [ -n "$server_pid" ] && break
    kill -0 "$run_pid" 2>/dev/null || { cat "$eddyd_log" >&2; fail "eddyd exited at start"; }
    sleep 0.2
  done
  [ -n "$server_pid" ] || fail "no eddyd process after 30 s"
  log "eddyd pid $server_pid (user $(ps -o user= -p "$server_pid")), listening on $server"
  [ "$(ps -o uid= -p "$server_pid" | tr -d ' ')" != 0 ] || fail "eddyd runs as root"
  local ok=0 out=""
  for _ in $(seq 60); do       # <= ~60 s
    if out=$(eddy --timeout=2 health 2>&1); then ok=1; break; fi
    kill -0 "$run_pid" 2>/dev/null || { cat "$eddyd_log" >&2; fail "eddyd exited"; }
    sleep 1
  done
  [ "$ok" = 1 ] || { cat "$eddyd_log" >&2; fail "eddy health never SERVING: $out"; }
  grep -q SERVING <<<"$out" || fail "eddy health said: $out"
  log "host eddy health: $out"
}
# stop_eddyd LOG: SIGTERM; eddyd must exit 0 within the grace (plus slack).
stop_eddyd() {
  local eddyd_log=$1 t0 deadline rc=0 ms
  t0=$(date +%s%N)
  kill -TERM "$server_pid"
  deadline=$((grace + 5))
  for _ in $(seq $((deadline * 10))); do
    kill -0 "$run_pid" 2>/dev/null || break
    sleep 0.1
  done
  if kill -0 "$run_pid" 2>/dev/null; then
    cat "$eddyd_log" >&2
    fail "eddyd still running ${deadline}s after SIGTERM (grace ${grace}s)"
  fi
  wait "$run_pid" || rc=$?
  run_pid=""; server_pid=""
  ms=$(( ($(date +%s%N) - t0) / 1000000 ))
  tail -n 5 "$eddyd_log" | sed 's/^/test-image:   eddyd: /' >&2
  [ "$rc" = 0 ] || fail "eddyd exited $rc after SIGTERM"
  log "eddyd exited 0 ${ms} ms after SIGTERM (grace ${grace}s)"
}

start_eddyd "$work/eddyd.log"

# The image's own CLI, as the HEALTHCHECK runs it (but on the test port).
out=$(timeout 60 buildah run --isolation chroot --network host "$run_ctr" -- \
        eddy --server="$server" --timeout=2 health 2>&1) || fail "in-image eddy health: $out"
log "in-image eddy health: $out"

id=$(eddy session create) || fail "session create"
[[ "$id" == "$replica/s-"* ]] || fail "session id '$id' does not name replica $replica"
log "session $id"
eddy watch "$id" --frames 3 >"$work/watch.out" 2>&1 || { cat "$work/watch.out" >&2; fail "watch"; }
[ -s "$work/watch.out" ] || fail "watch printed nothing"
log "watched 3 frames ($(wc -l <"$work/watch.out") lines)"
# The image's metrics endpoint (its runtime has prometheus-cpp and civetweb):
# the calls just made are counted.
python3 - "$metrics_port" <<'EOF' || fail "metrics from the image's eddyd"
import sys, urllib.request
text = urllib.request.urlopen("http://127.0.0.1:%s/metrics" % sys.argv[1], timeout=10).read().decode()
lines = dict(l.rsplit(" ", 1) for l in text.splitlines() if l and not l.startswith("#"))
create = 'eddy_rpc_handled_total{code="OK",method="CreateSession",service="eddy.v1.Sessions"}'
assert float(lines[create]) >= 1, lines.get(create)
assert float(lines["eddy_snapshots_sent_total"]) >= 3, lines["eddy_snapshots_sent_total"]
assert any(k.startswith("eddy_build_info{") for k in lines)
print("test-image: metrics: %d lines, CreateSession OK %s, snapshots sent %s" % (
    len(lines), lines[create], lines["eddy_snapshots_sent_total"]), file=sys.stderr)
EOF
phase "served health, session, watch, metrics"

# ---- 4b. the image's eddy-web in front of that eddyd: its page and a JSON
# endpoint from the host (the binary frames are tests/web's business).
web_port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
timeout 300 buildah run --isolation chroot --network host "$run_ctr" -- \
  eddy-web --listen=127.0.0.1:"$web_port" --server="$server" </dev/null >"$work/web.log" 2>&1 &
web_pid=$!
python3 - "$web_port" "$id" <<'EOF' || { cat "$work/web.log" >&2; fail "eddy-web from the image"; }
import json, sys, time, urllib.parse, urllib.request
port, sid = sys.argv[1], sys.argv[2]
base = "http://127.0.0.1:" + port
for _ in range(150):  # <= 30 s
    try:
        if urllib.request.urlopen(base + "/healthz", timeout=2).read() == b"ok\n":
            break
    except OSError:
        time.sleep(0.2)
else:
    sys.exit("eddy-web never answered /healthz")
page = urllib.request.urlopen(base + "/", timeout=5).read().decode()
assert "eddy sessions" in page, page[:200]
s = json.load(urllib.request.urlopen(base + "/api/session?id=" + urllib.parse.quote(sid), timeout=10))
assert s["id"] == sid, s
print("test-image:   eddy-web served / and /api/session (step %s)" % s["step"], file=sys.stderr)
EOF
# The gateway's own pid (buildah run's child), found by its unique port.
web_server_pid=$(pgrep -f -- "^[^ ]*eddy-web --listen=127.0.0.1:$web_port " | head -n1 || true)
[ -n "$web_server_pid" ] || fail "no eddy-web process"
kill -TERM "$web_server_pid"
timeout 10 tail --pid="$web_pid" -f /dev/null || fail "eddy-web did not stop on SIGTERM"
wait "$web_pid" || fail "eddy-web exited $? after SIGTERM"
web_pid=""
phase "eddy-web from the image"

# ---- 5. SIGTERM with a stream open: exit 0 within the grace period
"$cli" --server="$server" watch "$id" --frames 0 >/dev/null 2>&1 &
watch_pid=$!
sleep 1
kill -0 "$watch_pid" 2>/dev/null || fail "the long watch ended before SIGTERM"
stop_eddyd "$work/eddyd.log"
for _ in $(seq 50); do kill -0 "$watch_pid" 2>/dev/null || break; sleep 0.1; done
kill -0 "$watch_pid" 2>/dev/null && fail "the open watch did not end at shutdown"
watch_pid=""
final=$(sed -n "s|.*session $id: final checkpoint at step \([0-9]*\)\$|\1|p" "$work/eddyd.log")
[ -n "$final" ] || { cat "$work/eddyd.log" >&2; fail "no final checkpoint of $id in the log"; }
log "final checkpoint of $id at step $final, in the state volume: $(ls "$state" | tr '\n' ' ')"
phase "graceful shutdown"

# ---- 6. a restarted container on the same volume has the session back
start_eddyd "$work/eddyd2.log"
grep -q "session $id restored at step $final" "$work/eddyd2.log" \
  || { cat "$work/eddyd2.log" >&2; fail "$id was not restored at step $final"; }
eddy session get "$id" >"$work/get.out" 2>&1 || { cat "$work/get.out" >&2; fail "session get after restart"; }
step=$(awk '$1 == "step" {print $2}' "$work/get.out")
[ -n "$step" ] && [ "$step" -ge "$final" ] || { cat "$work/get.out" >&2; fail "restored step '$step' < $final"; }
grep -q "^checkpoint  *step " "$work/get.out" || { cat "$work/get.out" >&2; fail "no checkpoint status"; }
log "after the restart: $id at step $step ($(grep '^checkpoint' "$work/get.out" | sed 's/  */ /g'))"
stop_eddyd "$work/eddyd2.log"
phase "restart on the same volume"

log "PASS: image $size"
