#!/usr/bin/env bash
# deploy/quickstart.sh -- from a fresh Debian 12 machine to a finished collision
# through the job server: installs what is missing, builds (Release), starts
# `dustdemd serve` on loopback (a free port of 127.0.0.1) with a temporary
# state directory, submits the small example collision with `dustdem`, watches
# it with a live progress bar, prints the largest-remnant result (also kept in
# out/<scene>/result.json) and stops the daemon.
#
#   bash deploy/quickstart.sh [SCENE.json]      (default examples/collision_small.json)
#
# Without a daemon (a laptop, a Slurm job), the same scene runs in the
# foreground with: ./build/daemon/dustdemd run SCENE.json --out DIR
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:-examples/collision_small.json}
bash deploy/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"

state=$(mktemp -d)
./build/daemon/dustdemd serve --state "$state" --bind "tcp://127.0.0.1:*" 2>"$state/daemon.log" &
pid=$!
stop_daemon() {
  kill -TERM "$pid" 2>/dev/null && wait "$pid" 2>/dev/null || true
  rm -rf "$state"
}
trap stop_daemon EXIT

# The daemon writes the endpoint it bound into its state directory.
for _ in $(seq 100); do
  [ -s "$state/endpoint" ] && break
  kill -0 "$pid" 2>/dev/null || { cat "$state/daemon.log" >&2; exit 1; }
  sleep 0.1
done
DUSTDEM_ENDPOINT=$(cat "$state/endpoint")
export DUSTDEM_ENDPOINT
echo "quickstart: dustdemd serve on $DUSTDEM_ENDPOINT, state in $state"
./build/client/dustdem ping

id=$(./build/client/dustdem submit "$scene" --name quickstart | head -n 1)
./build/client/dustdem watch "$id"
./build/client/dustdem result "$id"
out="out/$(basename "$scene" .json)"
mkdir -p "$out"
./build/client/dustdem result "$id" --json >"$out/result.json"
echo "result: $out/result.json"
