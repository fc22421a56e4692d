#!/usr/bin/env bash
# ThreadSanitizer over the concurrency-heavy tests (the stream hub, the
# services and their scheduler, shutdown, the CLI end to end against a real
# eddyd) in build-tsan/, after scripts/test.sh has installed what is needed:
#   scripts/test-tsan.sh
#
# Debian's libraries are prebuilt without TSan, and TSan cannot see
# synchronisation done in uninstrumented code. Two consequences:
#   - Abseil's Mutex, which guards eddy's shared state, would look like no
#     lock at all (about a thousand false reports a binary). So this script
#     builds Abseil itself with TSan from Debian's source (the orig tarball
#     of libabsl-dev 20220623.1, checksum below, with Debian's options.h and
#     soname) and runs the tests against it (LD_LIBRARY_PATH); gRPC then
#     uses the instrumented Mutex too.
#   - gRPC's core hands calls between its threads through atomics TSan
#     cannot see, so races between two accesses in third-party code (gRPC's
#     arenas and callback machinery, the allocator) are reported without
#     being races. Each report is classified: eddy's when eddy's code
#     (server/, client/, tests/, namespace eddy:: but not the generated
#     eddy::v1) makes either racing access (build-tsan/tsan-eddy.txt), else
#     third-party (build-tsan/tsan-third-party.txt).
# Not yet a CI gate: eddy's frames also touch memory gRPC hands over (an
# interceptor's buffer, an arena block), so a few of "eddy's" reports are
# gRPC handoffs too, and the stalled-viewer test's timing does not hold
# under TSan. It exits non-zero when a test fails; the classification is
# printed for a person to read. A TSan build of gRPC would make it a gate.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

absl_version=20220623.1
absl_sha256=abfe2897f3a30edaa74bc34365afe3c2a3cd012091a97dc7e008f7016adcd5fe
absl=build-tsan/abseil
if [ ! -f "$absl/lib/libabsl_synchronization.so.20220623" ]; then
  scripts/install-packages.sh curl
  mkdir -p "$absl"
  curl -sSfL -o "$absl/src.tar.gz" \
    "http://deb.debian.org/debian/pool/main/a/abseil/abseil_${absl_version}.orig.tar.gz"
  echo "$absl_sha256  $absl/src.tar.gz" | sha256sum -c --quiet -
  rm -rf "$absl/src" && mkdir -p "$absl/src"
  tar xzf "$absl/src.tar.gz" -C "$absl/src" --strip-components=1
  # Debian's soname and configuration, so the instrumented libraries stand in
  # for the installed ones (same ABI).
  sed -i 's/SOVERSION "2206.0.0"/SOVERSION "20220623"/' "$absl/src/CMake/AbseilHelpers.cmake"
  cp /usr/include/absl/base/options.h "$absl/src/absl/base/options.h"
  cmake -S "$absl/src" -B "$absl/build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DBUILD_SHARED_LIBS=ON -DBUILD_TESTING=OFF -DCMAKE_CXX_STANDARD=17 -DABSL_PROPAGATE_CXX_STD=ON \
    "-DCMAKE_CXX_FLAGS=-fsanitize=thread -fno-omit-frame-pointer" >/dev/null
  cmake --build "$absl/build" --target synchronization -j"$(nproc)" >/dev/null
  mkdir -p "$absl/lib"
  find "$absl/build" -name '*.so.20220623' -exec cp -P {} "$absl/lib/" \;
fi

# -g1: line tables, so that reports name eddy's source files.
cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS=-g1 -DEDDY_DCHECK=ON \
  -DEDDY_WERROR=ON -DEDDY_SANITIZE=thread -DEDDY_BUILD_BENCH=OFF -DEDDY_BUILD_VIEWER=OFF >/dev/null
tests=(service/stream_hub_test service/sessions_service_test service/server_test
       service/shutdown_test service/fields_service_test service/studies_service_test
       client/cli_end_to_end_test)
cmake --build build-tsan -j"$(nproc)" --target eddyd eddy "${tests[@]##*/}"

logs=build-tsan/tsan-log
rm -rf "$logs" && mkdir -p "$logs"
export LD_LIBRARY_PATH="$root/$absl/lib"
# Reports go to files (one per process, eddyd children included); the tests'
# own results decide their exit codes.
export TSAN_OPTIONS="halt_on_error=0 exitcode=0 report_signal_unsafe=0 log_path=$root/$logs/report"
failed=()
for t in "${tests[@]}"; do
  if ! (cd build-tsan/tests && timeout 1800 "./$t" --gtest_brief=1 > "$root/$logs/${t##*/}.out" 2>&1); then
    failed+=("$t")
    tail -30 "$logs/${t##*/}.out" >&2
  fi
done

# Classify: a report whose first racing access (the first "#0" frame) or
# second one is in eddy's sources or namespace is eddy's.
shopt -s nullglob
reports=("$logs"/report.*)
: > build-tsan/tsan-eddy.txt
: > build-tsan/tsan-third-party.txt
awk -v root="$root" -v third="build-tsan/tsan-third-party.txt" -v ours="build-tsan/tsan-eddy.txt" '
  function flush() {
    if (blk == "") return
    n++
    if (mine) { m++; print blk > ours } else print blk > third
    blk = ""
  }
  /WARNING: ThreadSanitizer/ { flush(); frames = 0; mine = 0 }
  /^    #0 / {
    frames++
    if (frames <= 2 && (($2 ~ /^eddy::/ && $2 !~ /^eddy::v1::/) || index($0, root "/server/") ||
                        index($0, root "/client/") || index($0, root "/tests/"))) mine = 1
  }
  { if (/WARNING: ThreadSanitizer/ || blk != "") blk = blk $0 "\n" }
  END { flush(); printf "tsan: %d reports, %d with eddy code at a racing access (build-tsan/tsan-eddy.txt), %d between third-party accesses\n", n, m, n - m > "/dev/stderr" }
' /dev/null "${reports[@]}"
if ((${#failed[@]})); then
  echo "tsan: failed: ${failed[*]}" >&2
  exit 1
fi
