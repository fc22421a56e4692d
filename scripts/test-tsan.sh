#!/usr/bin/env bash
# ThreadSanitizer over the concurrency-heavy tests (CTest label "tsan": the
# services and their scheduler, the stream hub, shutdown, durability, TLS,
# the CLI end to end against a real eddyd, eddy-web and the browser tests,
# eddy-view's session link) in build-tsan/, after scripts/test.sh has
# installed what is needed:
#   scripts/test-tsan.sh
# It fails when a test fails or when ThreadSanitizer reports a race in which
# eddy's code makes one of the two accesses.
#
# Debian's libraries are prebuilt without TSan, and TSan cannot see
# synchronisation done in uninstrumented code:
#   - Abseil's Mutex guards eddy's shared state; uninstrumented, it would
#     look like no lock at all. So this script builds Abseil with TSan from
#     Debian's own source (the orig tarball of libabsl-dev 20220623.1,
#     checksum below, with Debian's options.h and soname) and the tests run
#     against it (LD_LIBRARY_PATH); gRPC's mutexes are Abseil's, so TSan sees
#     those too.
#   - gRPC and protobuf stay uninstrumented (building gRPC with TSan would
#     take longer than the rest of CI). TSAN_OPTIONS ignore_noninstrumented_
#     modules=1 ignores the memcpy/malloc/free calls made from inside them.
#     gRPC's core still hands calls between its threads with atomics TSan
#     cannot see, so hundreds of reports remain between gRPC's own accesses.
# Every report is sorted by who makes its racing accesses, by the rule
# documented in tests/sanitizers/tsan_reports.awk (in place of a suppression
# file, which cannot tell eddy's reactors from the gRPC frames beneath
# them): eddy's go to build-tsan/tsan-eddy.txt and fail the script, gRPC's
# to build-tsan/tsan-third-party.txt, counted. A canary
# (tests/sanitizers/tsan_canary.cc) races in eddy's code first; unless its
# races are all classified as eddy's the script fails, so the gate cannot
# go blind.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
jobs=$(nproc)

absl_version=20220623.1
absl_sha256=abfe2897f3a30edaa74bc34365afe3c2a3cd012091a97dc7e008f7016adcd5fe
absl=build-tsan/abseil
# Every Abseil library: an uninstrumented one mixed in (say random's, whose
# copy of the call_once template the dynamic linker may pick) breaks the
# happens-before edges of the instrumented ones.
if [ ! -f "$absl/lib/libabsl_flags_parse.so.20220623" ]; then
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
  cmake --build "$absl/build" -j"$jobs" >/dev/null
  mkdir -p "$absl/lib"
  find "$absl/build" -name '*.so.20220623' -exec cp -P {} "$absl/lib/" \;
fi

# -O1 (TSan's advice; it also compiles faster than Release's -O3) and -g1:
# line tables, so that reports name eddy's source files.
cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -DNDEBUG" \
  -DCMAKE_CXX_FLAGS=-g1 -DEDDY_DCHECK=ON -DEDDY_WERROR=ON -DEDDY_SANITIZE=thread \
  -DEDDY_BUILD_BENCH=OFF -DEDDY_BUILD_PYTHON=OFF -DEDDY_BUILD_VIEWER=ON -DEDDY_BUILD_WEB=ON >/dev/null
cmake --build build-tsan -j"$jobs" --target tsan_tests

logs=build-tsan/tsan-log
rm -rf "$logs" && mkdir -p "$logs"
export LD_LIBRARY_PATH="$root/$absl/lib"
# Reports go to files (one per process, eddyd children included); the
# classification below, not TSan's exit code, decides.
export TSAN_OPTIONS="ignore_noninstrumented_modules=1 halt_on_error=0 exitcode=0 report_signal_unsafe=0 log_path=$root/$logs/report"

# classify DIR: sorts DIR's reports into DIR/eddy.txt and DIR/third-party.txt
# by the rule in tests/sanitizers/tsan_reports.awk; prints "EDDY THIRD_PARTY".
classify() {
  shopt -s nullglob
  local reports=("$1"/report.*)
  awk -v root="$root" -v ours="$1/eddy.txt" -v third="$1/third-party.txt" \
    -f tests/sanitizers/tsan_reports.awk /dev/null "${reports[@]}"
}

# The canary: races in eddy's code (a plain int, and a std::vector whose
# racing accesses are inlined library code), all of which must count as
# eddy's.
mkdir -p "$logs/canary"
TSAN_OPTIONS="${TSAN_OPTIONS/log_path=*/log_path=$root/$logs/canary/report}" \
  build-tsan/tests/tsan_canary || true
read -r canary_eddy canary_third < <(classify "$logs/canary")
if ((canary_eddy < 2 || canary_third != 0)) ||
   ! grep -q '^    #0 Bump ' "$logs/canary/eddy.txt" ||
   ! grep -q '^    #0 std::vector' "$logs/canary/eddy.txt"; then
  echo "tsan: the canary's races in eddy's code were classified $canary_eddy eddy's," \
       "$canary_third third-party: the gate is blind ($logs/canary)" >&2
  exit 1
fi

status=0
ctest --test-dir build-tsan -L tsan --output-on-failure -j"$jobs" --timeout 900 || status=$?

read -r eddy_reports third_reports < <(classify "$logs")
cp "$logs/eddy.txt" build-tsan/tsan-eddy.txt 2>/dev/null || : > build-tsan/tsan-eddy.txt
cp "$logs/third-party.txt" build-tsan/tsan-third-party.txt 2>/dev/null || : > build-tsan/tsan-third-party.txt
echo "tsan: $eddy_reports report(s) with eddy's code at a racing access (build-tsan/tsan-eddy.txt)," \
     "$third_reports between gRPC's own accesses (build-tsan/tsan-third-party.txt); canary caught"
if [ "$eddy_reports" != 0 ]; then
  grep -E "^(WARNING|SUMMARY)|^  [A-Z]|^    #[0-3] " build-tsan/tsan-eddy.txt | head -200 >&2
  status=1
fi
exit "$status"
