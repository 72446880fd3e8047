#!/usr/bin/env bash
# scripts/demo.sh: builds prescient and runs its main job: `prescient demo`, the whole system end to end (operator,
# relay and robot processes on loopback UDP, the held-out generated Multiple-tasks motions and the real PutasideBox
# recordings through a 1.5 s round trip, with and without compensation, a fault run; about 20 minutes), then the
# offline experiments on the real recordings (Table S1 / Fig. 5, Table S2 / Fig. 7; leave-one-out, one minute).
# Extra arguments go to `prescient demo` (e.g. --quick: one motion per task, about 6 minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)" --target prescient_cli
mkdir -p out
./build/prescient demo --out out/demo "$@"
./build/prescient eval prediction data/putaside_box --json out/prediction_putaside.json --plot out/prediction_putaside.png
./build/prescient eval compensation data/putaside_box --sweep --json out/compensation_putaside.json \
  --plot out/compensation_putaside.png
echo "the demo's report: out/demo/report.html; offline figures: out/prediction_putaside.png, out/compensation_putaside.png"
