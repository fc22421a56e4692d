#!/usr/bin/env bash
# Builds the whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer
# (+ LeakSanitizer) in build-asan/ and runs it (after scripts/test.sh has
# installed what is needed):
#   scripts/test-sanitizers.sh
# UBSan aborts on its first report; leak suppressions (third-party code only,
# each with its reason) are in tests/sanitizers/lsan.supp.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

# -O1: ASan's advice (reports keep their frames), and it compiles faster
# than Release's -O3.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -DNDEBUG" \
  -DEDDY_DCHECK=ON -DEDDY_WERROR=ON -DEDDY_BUILD_BENCH=OFF "-DEDDY_SANITIZE=address;undefined" >/dev/null
cmake --build build-asan -j"$(nproc)"
export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:strict_init_order=1"
export LSAN_OPTIONS="suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" --timeout 900 -LE no_sanitizer \
  -E '^EddyView(Offscreen|Window)\.'
# eddy-view's real-binary tests load Mesa's OpenGL drivers, which it
# dlopens and unloads at exit: LSan then finds their allocations with no
# module left to name (so no suppression can match them). Those tests run
# with ASan and UBSan checks but without leak detection.
ASAN_OPTIONS="$ASAN_OPTIONS:detect_leaks=0" \
  ctest --test-dir build-asan --output-on-failure -j"$(nproc)" --timeout 900 -LE no_sanitizer \
  -R '^EddyView(Offscreen|Window)\.'
