#!/usr/bin/env bash
# deploy/test.sh -- install what is missing, build with warnings as errors and
# run the test suite; fuzz the protocol decoder and the file readers for a bounded time (clang);
# then the suite under AddressSanitizer and UndefinedBehaviorSanitizer.
#
#   bash deploy/test.sh            # everything (what CI runs)
#   DUST_SKIP_SANITIZE=1 DUST_SKIP_FUZZ=1 bash deploy/test.sh   # the Release suite only
#   DUST_FUZZ_SECONDS=600 bash deploy/test.sh                   # fuzz longer
#   DUST_SKIP_CUDA=1 bash deploy/test.sh                        # no CUDA compile check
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

# The CUDA engine (docs/gpu.md): compiled wherever nvcc is installed, so that
# it cannot rot; its tests run where a GPU is visible (skipped otherwise).
if [ -z "${DUST_SKIP_CUDA:-}" ] && { command -v nvcc >/dev/null || [ -x /usr/local/cuda/bin/nvcc ]; }; then
  echo "== CUDA engine: build (core only) and the gpu tests =="
  cmake -S . -B build-cuda -DCMAKE_BUILD_TYPE=Release -DDUST_CORE_ONLY=ON -DDUST_CUDA=ON -DDUST_WERROR=ON >/dev/null
  cmake --build build-cuda -j"$jobs" --target core_engine_gpu bench_gpu
  ctest --test-dir build-cuda --output-on-failure -L gpu
fi

# libFuzzer on the protocol decoder, the HDF5 readers (checkpoints,
# snapshots, particle sets, fed from memory) and the CSV particle reader
# (clang only; each corpus is also replayed by ctest above), a third of
# DUST_FUZZ_SECONDS each.  New inputs go to build-fuzz/corpus*; a crash
# input is written to the current directory and fails this script; so does
# an allocation over -malloc_limit_mb or a process over -rss_limit_mb (a
# reader must not allocate much beyond its input: docs/checkpoint.md).
if [ -z "${DUST_SKIP_FUZZ:-}" ] && command -v clang >/dev/null; then
  secs=${DUST_FUZZ_SECONDS:-60}
  share=$(( (secs + 2) / 3 ))
  echo "== libFuzzer: the protocol decoder, the HDF5 readers, the CSV reader, ${share} s each =="
  CC=clang cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDUST_FUZZ=ON >/dev/null
  cmake --build build-fuzz -j"$jobs" --target fuzz_messages fuzz_hdf5 fuzz_csv
  mkdir -p build-fuzz/corpus build-fuzz/corpus-hdf5 build-fuzz/corpus-csv
  ./build-fuzz/tests/fuzz/fuzz_messages -max_total_time="$share" -max_len=65536 -timeout=5 -rss_limit_mb=2048 \
    -print_final_stats=1 build-fuzz/corpus tests/fuzz/corpus 2>&1 | tail -n 12
  # HDF5 leaks a little on some corrupt-file error paths (tests/checkpoint/lsan.supp)
  LSAN_OPTIONS=suppressions=$PWD/tests/checkpoint/lsan.supp:print_suppressions=0 \
    ./build-fuzz/tests/fuzz/fuzz_hdf5 -max_total_time="$share" -max_len=131072 -timeout=10 -rss_limit_mb=2048 \
    -malloc_limit_mb=160 -print_final_stats=1 build-fuzz/corpus-hdf5 tests/fuzz/corpus-hdf5 2>&1 | tail -n 12
  ./build-fuzz/tests/fuzz/fuzz_csv -max_total_time="$share" -max_len=65536 -timeout=5 -rss_limit_mb=1024 \
    -malloc_limit_mb=64 -print_final_stats=1 build-fuzz/corpus-csv tests/fuzz/corpus-csv 2>&1 | tail -n 12
fi

if [ -z "${DUST_SKIP_SANITIZE:-}" ]; then
  echo "== ASan/UBSan build =="
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DDUST_WERROR=ON -DDUST_SANITIZE=ON -DDUST_LONG_TESTS=OFF >/dev/null
  cmake --build build-asan -j"$jobs"
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  # shellcheck disable=SC2086
  ctest --test-dir build-asan --output-on-failure -j"$jobs" -LE long $args
fi
