# search.sh -- a threshold-search campaign (issue 20) through the Slurm
# executor: its runs are made as the search chooses them and each becomes a
# Slurm batch job like any other (sbatch, the job folder's slurm.json,
# COMPLETED), and the search ends with the same runs, x and outcomes as the
# same campaign through the local executor (the choice depends on outcomes
# alone, not on where or in which order the runs ran).
. "$(dirname "$0")/lib.sh"

cat >"$TMP/pv.json" <<'J'
{ "name": "pvs",
  "scene": { "setup": { "kind": "pair" } },
  "search": { "key": "setup.relative_velocity", "range": [0.05, 20], "budget": 5, "batch": 2, "precision": 0.5 } }
J
campaign_done() {
    client campaign status pvs --json >"$TMP/cs.json" 2>/dev/null && [ "$(json "$TMP/cs.json" 'r["state"]')" = done ]
}
runs_table() {
    python3 - "$1" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
for x in sorted(r["runs"], key=lambda x: x["job"]):
    print(x["job"], "%.17g" % x["x"], x.get("outcome", ""), x["state"])
PY
}

start_daemon loc --workers 2
client campaign submit "$TMP/pv.json" >/dev/null 2>"$TMP/sub.err" || fail "submit (local): $(cat "$TMP/sub.err")"
await "the local search done" campaign_done
runs_table "$TMP/cs.json" >"$TMP/local.txt"
stop_daemon loc

start_slurm_daemon s
client campaign submit "$TMP/pv.json" >/dev/null 2>"$TMP/sub.err" || fail "submit (slurm): $(cat "$TMP/sub.err")"
await "the search through Slurm done" campaign_done
runs_table "$TMP/cs.json" >"$TMP/slurm.txt"
cmp -s "$TMP/local.txt" "$TMP/slurm.txt" || {
    diff "$TMP/local.txt" "$TMP/slurm.txt" >&2
    fail "the search through Slurm made other runs than through the local executor"
}
n=0
for id in $(cut -d' ' -f1 "$TMP/slurm.txt"); do
    s1=$(sid "$id")
    echo "$s1" | grep -Eq '^[0-9]+$' || fail "$id: no Slurm job id recorded: '$s1'"
    wait_until "Slurm job $s1 of $id COMPLETED" 300 sh -c "[ \"\$(squeue -h -t all -j $s1 -o %T)\" = COMPLETED ]"
    n=$((n + 1))
done
stop_daemon s
note "ok: $n runs, each a Slurm job, the same as through the local executor"
