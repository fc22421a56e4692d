#!/usr/bin/env bash
# Builds the fuzz targets (tests/fuzz: clang 14 + libFuzzer, with ASan +
# UBSan and EDDY_DCHECK contracts on) in build-fuzz/ and runs each from its
# seed corpus for FUZZ_SECONDS seconds (default 30), one per core at a time:
#   scripts/test-fuzz.sh [target...]        (default: every fuzz_* target)
#   FUZZ_SECONDS=600 scripts/test-fuzz.sh recording
# The corpora in tests/fuzz/corpus/ are read, never written: new inputs go
# to build-fuzz/corpus/<target>/. A finding fails the script and leaves the
# input as build-fuzz/artifacts/<target>-crash-*; add it to the target's
# corpus (as regression-<what>) with the fix.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
seconds=${FUZZ_SECONDS:-30}

scripts/install-packages.sh clang-14 libfuzzer-14-dev
CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DEDDY_DCHECK=ON "-DEDDY_SANITIZE=address;undefined" -DEDDY_BUILD_FUZZERS=ON \
  -DEDDY_BUILD_TESTS=OFF -DEDDY_BUILD_BENCH=OFF -DEDDY_BUILD_VIEWER=OFF >/dev/null
cmake --build build-fuzz --target fuzzers -j"$(nproc)"

targets=("$@")
if ((${#targets[@]} == 0)); then
  for f in tests/fuzz/corpus/*/; do targets+=("$(basename "$f")"); done
fi
export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
mkdir -p build-fuzz/artifacts
# fuzz TARGET: one run; its summary line goes to build-fuzz/TARGET.result,
# which a finding leaves absent.
fuzz() {
  local t=$1 work="build-fuzz/corpus/$1"
  mkdir -p "$work"
  # -timeout: one input taking 10 s is a finding (cheap limits make every
  # valid request fast); -rss_limit_mb: so is a 2 GiB process.
  if build-fuzz/tests/fuzz/"fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
      -print_final_stats=1 -artifact_prefix="$root/build-fuzz/artifacts/$t-" \
      "$work" "tests/fuzz/corpus/$t" >"build-fuzz/$t.log" 2>&1; then
    echo "fuzz_$t: $(grep -E 'stat::number_of_executed_units' "build-fuzz/$t.log" | awk '{print $2}') runs," \
      "$(grep -E '^#[0-9]+.*(DONE|pulse)' "build-fuzz/$t.log" | tail -1 | grep -oE 'cov: [0-9]+')" \
      > "build-fuzz/$t.result"
  fi
}
# One fuzzer per core at a time (each is single-threaded), so every target
# still gets its FUZZ_SECONDS of a whole core.
running=0
for t in "${targets[@]}"; do
  rm -f "build-fuzz/$t.result"
  fuzz "$t" &
  if ((++running >= $(nproc))); then
    wait -n
    ((running--))
  fi
done
wait
failed=()
for t in "${targets[@]}"; do
  if [ ! -s "build-fuzz/$t.result" ]; then
    echo "fuzz_$t: FAILED (log: build-fuzz/$t.log)" >&2
    tail -40 "build-fuzz/$t.log" >&2
    failed+=("$t")
  else
    cat "build-fuzz/$t.result"
  fi
done
if ((${#failed[@]})); then
  echo "fuzzers with findings: ${failed[*]}" >&2
  exit 1
fi
