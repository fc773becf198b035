#!/usr/bin/env bash
# deploy/test.sh -- install what is missing, build with warnings as errors and
# run the test suite; then the same suite under AddressSanitizer and
# UndefinedBehaviorSanitizer.
#
#   bash deploy/test.sh            # everything (what CI runs)
#   DUST_SKIP_SANITIZE=1 bash deploy/test.sh   # the Release suite only
#   DUST_CTEST_ARGS="-L fast" bash deploy/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/setup.sh
jobs=$(nproc)
args=${DUST_CTEST_ARGS:-}

echo "== Release build (-Werror) =="
cmake -S . -B build-ci -DCMAKE_BUILD_TYPE=Release -DDUST_WERROR=ON >/dev/null
cmake --build build-ci -j"$jobs"
# shellcheck disable=SC2086
ctest --test-dir build-ci --output-on-failure -j"$jobs" $args

if [ -z "${DUST_SKIP_SANITIZE:-}" ]; then
  echo "== ASan/UBSan build =="
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DDUST_WERROR=ON -DDUST_SANITIZE=ON -DDUST_LONG_TESTS=OFF >/dev/null
  cmake --build build-asan -j"$jobs"
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  # shellcheck disable=SC2086
  ctest --test-dir build-asan --output-on-failure -j"$jobs" -LE long $args
fi
