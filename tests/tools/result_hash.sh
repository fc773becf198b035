#!/bin/sh
# result_hash.sh RESULT.json... -- sha256 of each result.json with its
# wall- and CPU-time fields removed (any key naming wall or cpu time, at
# any depth), keys sorted: equal hashes mean the runs agree bitwise in
# every number the physics writes.  Used to show that a restructuring
# changes no result (issue 18); prints "HASH  FILE" lines like sha256sum.
set -eu
[ $# -ge 1 ] || { echo "usage: $0 RESULT.json..." >&2; exit 2; }
for f in "$@"; do
    h=$(python3 - "$f" <<'PY'
import hashlib, json, re, sys
timed = re.compile(r"(wall|cpu)(_|$)|_wall|_cpu|seconds$")
def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if not timed.search(k)}
    if isinstance(o, list):
        return [strip(v) for v in o]
    return o
with open(sys.argv[1]) as fh:
    doc = json.load(fh)
text = json.dumps(strip(doc), sort_keys=True, separators=(",", ":"))
print(hashlib.sha256(text.encode()).hexdigest())
PY
)
    printf '%s  %s\n' "$h" "$f"
done
