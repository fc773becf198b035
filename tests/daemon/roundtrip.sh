# roundtrip.sh -- submit -> status -> watch -> result for a small collision
# through a real daemon on ipc://; the result equals `dustdemd run` of the
# same scene bit for bit (every byte of result.json but wall_seconds), and
# `result --json` prints exactly the keys of result.json.  Also: the first
# line of submit is the id alone; status --json parses; result of an
# unfinished job exits 4 (that job held at step 100 until it is cancelled:
# DUSTDEM_HOLD); of an unknown job 3; ping answers.
. "$(dirname "$0")/lib.sh"

tiny_scene "$TMP/tiny.json" 4
tiny_scene "$TMP/slow.json" 5 3e-5
DUSTDEM_HOLD=slow-1/step:100 start_daemon s

client ping >"$TMP/ping.out" || fail "ping failed"
grep -q "^dustdemd .* (protocol 1)" "$TMP/ping.out" || fail "ping output: $(cat "$TMP/ping.out")"

client submit "$TMP/tiny.json" --name tiny >"$TMP/submit.out" 2>"$TMP/submit.err" || fail "submit failed"
id=$(head -n 1 "$TMP/submit.out")
echo "$id" | grep -Eq '^[a-z0-9]{12}$' || fail "first line of submit is not an id: '$id'"
client status "$id" >"$TMP/status.out" || fail "status failed"
grep -q "^job  *$id" "$TMP/status.out" || fail "status does not name the job"

client watch "$id" --interval 0.2 2>"$TMP/watch.err" || fail "watch exit $?"
grep -q "done" "$TMP/watch.err" || fail "watch did not report done"
client result "$id" --json >"$TMP/result.json" || fail "result --json failed"
client result "$id" >"$TMP/result.txt" || fail "result failed"
grep -q "^outcome " "$TMP/result.txt" || fail "result summary lacks the outcome"
# The drift relative to the run's largest energy scale, recomputed here from
# result.json: the largest |term| (all but the totals) of the two books.
python3 -c 'import json, re, sys
r = json.load(open(sys.argv[1]))
e = r["energy"]
scale = max(abs(v) for b in ("initial", "final") for k, v in e[b].items() if k != "total")
m = re.search(r"^energy drift +(\S+) J \((\S+) of the run.s largest energy scale, (\S+) J\)$", open(sys.argv[2]).read(), re.M)
assert m, "no relative energy drift line"
# printed with 4 and 3 significant digits: compare to that precision
assert abs(float(m.group(3)) - scale) <= 1e-3 * scale, (m.group(3), scale)
assert abs(float(m.group(2)) - e["drift"] / scale) <= 1e-2 * abs(e["drift"] / scale), (m.group(2), e["drift"] / scale)
' "$TMP/result.json" "$TMP/result.txt" || fail "the relative energy drift of the result view is wrong: $(grep drift "$TMP/result.txt")"

"$DUSTDEMD" run "$TMP/tiny.json" --out "$TMP/ref" --quiet >/dev/null 2>&1 || fail "dustdemd run failed"
same_result "$TMP/result.json" "$TMP/ref/result.json"
cmp -s "$TMP/result.json" "$TMP/s/jobs/$id/result.json" || fail "result --json differs from the job's result.json"
python3 -c 'import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
sys.exit(0 if list(a) == list(b) else 1)' "$TMP/result.json" "$TMP/ref/result.json" ||
    fail "result --json keys differ from dustdemd run's"

client status "$id" --json >"$TMP/st.json" || fail "status --json failed"
[ "$(json "$TMP/st.json" 'r["jobs"][0]["state"]')" = done ] || fail "state is not done"
[ "$(json "$TMP/st.json" 'type(r["jobs"][0]["step"]) is int and r["jobs"][0]["step"] > 0')" = True ] ||
    fail "step is not a positive integer"

# unfinished: exit 4; unknown: exit 3
slow=$(client submit "$TMP/slow.json" --id slow-1 2>/dev/null | head -n 1)
[ "$slow" = slow-1 ] || fail "submit gave '$slow'"
await_hold "$(job_dir slow-1)" step:100
wait_for "$slow" 'j["state"] == "running"' 300
client result "$slow" --json >/dev/null 2>"$TMP/unfinished.err"
rc=$?
[ $rc -eq 4 ] || fail "result of a running job exited $rc, not 4"
grep -q "not_finished" "$TMP/unfinished.err" || fail "no not_finished message"
client result nosuchjob >/dev/null 2>&1
rc=$?
[ $rc -eq 3 ] || fail "result of an unknown job exited $rc, not 3"
client cancel "$slow" >/dev/null || fail "cancel failed"
wait_for "$slow" 'j["state"] == "cancelled"' 300

stop_daemon s
note ok
