# bulk.sh -- a campaign of 1 000 runs is written by the store's bulk lane, in
# group commits, while the daemon goes on answering (daemon/serve/store.h).
#   - held: DUSTDEM_STORE_HOLD=bulk:2 stops the bulk lane before its second
#     group, so the campaign is provably half-written; meanwhile status, ping,
#     cancel of a plain job, a plain submit and cancel of a run whose folder
#     is not written yet are all answered (with the tests' short client
#     timeouts), and when the cancel's reply arrives the campaign's folders
#     are not all there (a single FIFO writer answered it only after the last
#     one); released, every run gets its folder, the cancelled run's says
#     cancelled;
#   - SIGKILL while the bulk lane is held, then a restart without the hold:
#     every job acknowledged (the plain ones, the campaign) is there, the
#     runs' folders still missing are created, no folder is half made;
#   - SIGKILL during a burst of plain submits from several clients: every
#     job whose submit was acknowledged is there after the restart.
. "$(dirname "$0")/lib.sh"

cat >"$TMP/big.json" <<'J'
{ "name": "big",
  "scene": { "setup": { "kind": "collision", "aggregate": { "filling_factor": 0.4 } } },
  "vary": { "setup.aggregate.radius_over_r1": [5, 6],
            "setup.relative_velocity": [40, 100],
            "runs": 250 } }
J
tiny_scene "$TMP/long.json" 5 1  # runs far longer than the test: it holds the one worker
tiny_scene "$TMP/p.json" 5

# runs of the campaign whose folder holds a status file
folders() {
    n=0
    for d in "$1"/jobs/big-p*; do
        [ -f "$d/status.json" ] && n=$((n + 1))
    done
    echo $n
}

wait_file() {
    t0=$(date +%s)
    while [ ! -e "$1" ]; do
        [ $(($(date +%s) - t0)) -lt "$2" ] || fail "$1 did not appear within $2 s"
        sleep 0.05
    done
}

# every job folder holds a readable scene and status, or is not a job folder at all
whole_folders() {
    python3 - "$1" <<'PY' || fail "a half-made job folder in $1"
import json, os, sys
root = os.path.join(sys.argv[1], "jobs")
for d in os.listdir(root):
    p = os.path.join(root, d)
    names = set(os.listdir(p))
    if "scene.json" in names or "status.json" in names:
        json.load(open(os.path.join(p, "scene.json")))
        st = json.load(open(os.path.join(p, "status.json")))
        assert st["jobs"][0]["job"] == d, d
PY
}

# ---- held in the middle of the campaign's folders
export DUSTDEM_STORE_HOLD=bulk:2
start_daemon h --workers 1 --max-queued 2000
unset DUSTDEM_STORE_HOLD
client submit "$TMP/long.json" --id long --priority 100 >/dev/null || fail "submit long"
wait_for long 'j["state"] == "running"' 120
client submit "$TMP/p.json" --id plain >/dev/null || fail "submit plain"
DD_TIMEOUT=120 client campaign submit "$TMP/big.json" >"$TMP/sub.out" 2>"$TMP/sub.err" ||
    fail "campaign submit: $(cat "$TMP/sub.err")"
# one try, however long it takes (a retry of a cancel is answered from memory): the reply comes once the
# cancel is on disk, and that must not wait for the campaign's folders
DD_TIMEOUT=120 DD_RETRIES=0 client cancel plain >"$TMP/cancel.out" 2>&1 ||
    fail "cancel while the campaign is written: $(cat "$TMP/cancel.out")"
n=$(folders "$TMP/h")
[ "$n" -lt 1000 ] || fail "the cancel was answered only after all $n folders of the campaign were written"
[ "$(json "$TMP/h/jobs/plain/status.json" 'r["jobs"][0]["state"]')" = cancelled ] ||
    fail "the cancel was answered before it was on disk"
wait_file "$TMP/h/hold.store-bulk-2" 120
n=$(folders "$TMP/h")
[ "$n" -ge 1 ] && [ "$n" -lt 1000 ] || fail "held: $n folders of the campaign"
note "bulk lane held with $n of 1000 folders written"
client status plain --json >"$TMP/st.json" || fail "status while held"
[ "$(json "$TMP/st.json" 'r["jobs"][0]["state"]')" = cancelled ] || fail "plain is not cancelled"
client ping >/dev/null || fail "ping while held"
# the server creates a big campaign's jobs a chunk per turn of its loop: wait for this one's
wait_for big-p3-r250 'j["state"] == "queued"' 120
client submit "$TMP/p.json" --id plain2 >/dev/null || fail "a plain submit while held"
[ -f "$TMP/h/jobs/plain2/scene.json" ] || fail "plain2 acknowledged without its folder"
[ ! -e "$TMP/h/jobs/big-p3-r250" ] || fail "big-p3-r250 written already: pick a later run"
DD_TIMEOUT=120 DD_RETRIES=0 client cancel big-p3-r250 >"$TMP/cancel2.out" 2>&1 || fail "cancel of an unwritten run: $(cat "$TMP/cancel2.out")"
[ "$(json "$TMP/h/jobs/big-p3-r250/status.json" 'r["jobs"][0]["state"]')" = cancelled ] ||
    fail "big-p3-r250's folder does not say cancelled"
[ -e "$TMP/h/hold.store-bulk-2" ] && [ "$(folders "$TMP/h")" -lt 1000 ] || fail "the hold ended by itself"
rm -f "$TMP/h/hold.store-bulk-2"
t0=$(date +%s)
while [ "$(folders "$TMP/h")" -lt 1000 ]; do
    [ $(($(date +%s) - t0)) -lt 300 ] || fail "released: only $(folders "$TMP/h") of 1000 folders within 300 s"
    sleep 0.2
done
[ "$(json "$TMP/h/jobs/big-p3-r250/status.json" 'r["jobs"][0]["state"]')" = cancelled ] ||
    fail "big-p3-r250 lost its cancel"
client list --name big --limit 10000 --json >"$TMP/list.json" || fail "list"
[ "$(json "$TMP/list.json" 'len(r["jobs"])')" = 1000 ] || fail "list: $(json "$TMP/list.json" 'len(r["jobs"])') runs"
whole_folders "$TMP/h"
client cancel long >/dev/null || fail "cancel long"
client campaign cancel big >/dev/null || fail "campaign cancel"
stop_daemon h

# ---- SIGKILL while the campaign is half written
export DUSTDEM_STORE_HOLD=bulk:3
start_daemon k --workers 1 --max-queued 2000
unset DUSTDEM_STORE_HOLD
client submit "$TMP/long.json" --id long --priority 100 >/dev/null || fail "submit long"
DD_TIMEOUT=120 client campaign submit "$TMP/big.json" >/dev/null 2>"$TMP/sub.err" || fail "campaign submit: $(cat "$TMP/sub.err")"
wait_file "$TMP/k/hold.store-bulk-3" 120
for i in 1 2 3 4 5; do
    client submit "$TMP/p.json" --id "acked$i" >/dev/null || fail "submit acked$i while held"
done
kill -KILL "$PID_k"
wait "$PID_k" 2>/dev/null
n=$(folders "$TMP/k")
[ "$n" -lt 1000 ] || fail "killed after the whole campaign was written"
note "killed with $n of 1000 folders written"
whole_folders "$TMP/k"
rm -f "$TMP/k/hold.store-bulk-3"
start_daemon k --workers 1 --max-queued 2000
for id in long acked1 acked2 acked3 acked4 acked5; do
    client status "$id" >/dev/null 2>&1 || fail "acknowledged job $id lost by the SIGKILL"
done
t0=$(date +%s)
while [ "$(folders "$TMP/k")" -lt 1000 ]; do
    [ $(($(date +%s) - t0)) -lt 300 ] || fail "after restart: only $(folders "$TMP/k") of 1000 folders within 300 s"
    sleep 0.2
done
client list --name big --limit 10000 --json >"$TMP/list.json" || fail "list"
[ "$(json "$TMP/list.json" 'len(r["jobs"])')" = 1000 ] || fail "after restart: $(json "$TMP/list.json" 'len(r["jobs"])') runs"
client cancel long >/dev/null || fail "cancel long"
client campaign cancel big >/dev/null || fail "campaign cancel"
stop_daemon k

# ---- SIGKILL during a burst of plain submits from four clients
start_daemon b --workers 1 --max-queued 2000
client submit "$TMP/long.json" --id long --priority 100 >/dev/null || fail "submit long"
for c in 1 2 3 4; do
    (
        i=1
        while [ $i -le 100 ]; do
            DD_RETRIES=0 client submit "$TMP/p.json" --id "b$c-$i" >/dev/null 2>&1 || exit 0
            echo "b$c-$i" >>"$TMP/acked.$c"
            i=$((i + 1))
        done
    ) &
done
t0=$(date +%s)
while [ "$(cat "$TMP"/acked.* 2>/dev/null | wc -l)" -lt 20 ]; do
    [ $(($(date +%s) - t0)) -lt 120 ] || fail "burst: fewer than 20 submits acknowledged within 120 s"
    sleep 0.05
done
kill -KILL "$PID_b"
wait "$PID_b" 2>/dev/null
wait
acked=$(cat "$TMP"/acked.* | wc -l)
whole_folders "$TMP/b"
start_daemon b --workers 1 --max-queued 2000
client list --limit 10000 --json >"$TMP/list.json" || fail "list"
for id in $(cat "$TMP"/acked.*); do
    grep -q "\"$id\"" "$TMP/list.json" || fail "acknowledged job $id lost by the SIGKILL"
done
note "all $acked acknowledged submits of the burst survived the SIGKILL"
client cancel long >/dev/null || fail "cancel long"
stop_daemon b
note "ok"
