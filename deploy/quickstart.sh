#!/usr/bin/env bash
# deploy/quickstart.sh -- from a fresh Debian 12 machine to a finished collision:
# installs what is missing, builds (Release), and runs the small example
# collision in the foreground with live progress and the largest-remnant result.
#
#   bash deploy/quickstart.sh [SCENE.json]      (default examples/collision_small.json)
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:-examples/collision_small.json}
bash deploy/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"
out="out/$(basename "$scene" .json)"
./build/daemon/dustdemd run "$scene" --out "$out" --threads "$(nproc)"
echo "result: $out/result.json"
