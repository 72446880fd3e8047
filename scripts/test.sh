#!/usr/bin/env bash
# scripts/test.sh: builds with warnings as errors and runs the whole test suite, then again under
# AddressSanitizer + UndefinedBehaviorSanitizer, then a quick smoke run of the benchmarks.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)

echo "== release build (-Werror)"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DPRESCIENT_WERROR=ON -DPRESCIENT_BUILD_TESTS=ON >/dev/null
cmake --build build -j"$jobs"
ctest --test-dir build --output-on-failure --no-tests=error -j"$jobs"
echo "== release tests done at $((SECONDS / 60)) min"

# without libtorch (PRESCIENT_LSTM=OFF): proves the core builds and passes without it, and keeps ASan out of libtorch
echo "== sanitizer build (ASan + UBSan, -Werror, no LSTM)"
# -g1: line tables only (ASan's reports keep file:line); a unity build: the heavy headers (Eigen, GoogleTest, CLI11,
# nlohmann-json) compiled once per batch of eight files, not once per file. Together they halve this build's time.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" -DCMAKE_UNITY_BUILD=ON \
  -DPRESCIENT_WERROR=ON -DPRESCIENT_BUILD_TESTS=ON -DPRESCIENT_SANITIZE=ON -DPRESCIENT_LSTM=OFF >/dev/null
cmake --build build-asan -j"$jobs"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# left out under the sanitizers: the QP timing benchmark (timings under ASan mean nothing)
ctest --test-dir build-asan --output-on-failure --no-tests=error -j"$jobs" -E '^QpBench\.'
echo "== sanitizer tests done at $((SECONDS / 60)) min"

echo "== benchmark smoke run"
./build/prescient bench --quick >/dev/null
echo "all tests passed (release and sanitizers) in $((SECONDS / 60)) min"
