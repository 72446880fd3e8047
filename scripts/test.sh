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

echo "== engine package (a tree configured without MuJoCo, GStreamer and EGL; installed; a project built on it)"
# hidden from this configure: MuJoCo's CMake package, every pkg-config module (GStreamer, OSMesa, Ipopt) and the
# EGL headers; the engine must build and pass its tests, and the modules that need them be switched off, not fail
engine_log=$(mktemp)
PKG_CONFIG_LIBDIR=/nonexistent cmake -S . -B build-engine -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_UNITY_BUILD=ON \
  -DCMAKE_CXX_FLAGS_RELEASE="-O1" -DPRESCIENT_WERROR=ON -DPRESCIENT_BUILD_TESTS=ON -DPRESCIENT_LSTM=OFF \
  -DCMAKE_DISABLE_FIND_PACKAGE_mujoco=ON -DPRESCIENT_EGL_INCLUDE_DIR=/nonexistent >"$engine_log"
for off in sim video runtime; do
  grep -q "module $off OFF" "$engine_log" || { cat "$engine_log"; echo "engine tree: module $off not switched off"; exit 1; }
done
cmake --build build-engine -j"$jobs" --target prescient_core prescient_promp prescient_compensate test_core test_promp test_compensate
for t in core promp compensate; do ./build-engine/test_$t --gtest_brief=1; done
prefix=$(mktemp -d)
cmake --install build-engine --component engine --prefix "$prefix" >/dev/null
cmake -S examples/engine_consumer -B "$prefix/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$prefix/consumer"
./build/prescient train data/putaside_box -o "$prefix/model.json" >/dev/null
"$prefix/consumer/engine_consumer" "$prefix/model.json" | tee "$prefix/consumer.txt"
grep -q "compensated" "$prefix/consumer.txt" || { echo "engine_consumer: the compensator never compensated"; exit 1; }
rm -rf "$prefix" "$engine_log"
echo "== engine package done at $((SECONDS / 60)) min"

echo "== benchmark smoke run"
./build/prescient bench --quick >/dev/null
echo "all tests passed (release and sanitizers) in $((SECONDS / 60)) min"
