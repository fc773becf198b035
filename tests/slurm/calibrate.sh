# calibrate.sh -- --slurm-time auto takes its rate from the jobs the server
# has finished: the time limit sbatch receives for the same long scene
# follows the fixed --slurm-rate while fewer than 3 jobs are done, and the
# rate measured on them (their particles x steps over their wall seconds, as
# recorded in their status) once 3 are.  The long scene's runs are held at
# their start (DUSTDEM_HOLD) and cancelled: only their limits are read
# (scontrol's TimeLimit).  No timing is guessed: the expected limit comes
# from the recorded figures.
. "$(dirname "$0")/lib.sh"

tiny_scene "$TMP/tiny.json" 4
tiny_scene "$TMP/big.json" 4 1e-2 # about 7e8 steps: hours at any rate, never run
# a fixed rate no run reaches (1000 particle-steps/s), so that the two limits
# differ whatever this machine's speed
DUSTDEM_HOLD=big-0/start,big-1/start start_slurm_daemon s --slurm-time-max 5256000 --slurm-rate 1000

# TimeLimit of Slurm job $1 in minutes
limit_min() {
    scontrol -o show job "$1" | python3 -c 'import re, sys
t = re.search(r"TimeLimit=(\S+)", sys.stdin.read()).group(1)
d, _, hms = t.rpartition("-")
p = [int(x) for x in hms.split(":")]
while len(p) < 3: p.insert(0, 0)
print(int(d or 0) * 1440 + p[0] * 60 + p[1] + (p[2] > 0))'
}

# limit of the long scene submitted as $1, then cancelled
big_limit() {
    client submit "$TMP/big.json" --id "$1" > /dev/null 2>&1 || fail "submit $1"
    await_hold "$(jdir "$1")" start
    l=$(limit_min "$(sid "$1")")
    client cancel "$1" > /dev/null || fail "cancel $1"
    wait_for "$1" 'j["state"] == "cancelled"' 300
    echo "$l"
}

client submit "$TMP/tiny.json" --id tiny-1 > /dev/null 2>&1 || fail "submit tiny-1"
wait_for tiny-1 'j["state"] == "done"' 300
grep -q "job=tiny-1 submitted to Slurm.*auto: the fixed --slurm-rate 1e+03 x 1 CPU until 3 jobs have finished (0 so far)" "$TMP/s.log" ||
    fail "tiny-1's submission does not say it used the fixed rate: $(grep 'job=tiny-1 submitted' "$TMP/s.log")"
l0=$(big_limit big-0)
grep -q "job=big-0 submitted to Slurm.*fixed --slurm-rate.*(1 so far)" "$TMP/s.log" || fail "big-0 did not use the fixed rate"
for k in 2 3; do
    client submit "$TMP/tiny.json" --id "tiny-$k" > /dev/null 2>&1 || fail "submit tiny-$k"
    wait_for "tiny-$k" 'j["state"] == "done"' 300
done
for k in 1 2 3; do client status "tiny-$k" --json > "$TMP/st$k.json" || fail "status tiny-$k"; done
rate=$(python3 -c 'import json, sys
js = [json.load(open(f))["jobs"][0] for f in sys.argv[1:]]
print("%.17g" % (sum(j["n_particles"] * j["step"] for j in js) / sum(j["wall_seconds"] for j in js)))' "$TMP"/st[123].json)
l1=$(big_limit big-1)
grep -q "job=big-1 submitted to Slurm.*particle-steps/s measured on 3 finished jobs" "$TMP/s.log" ||
    fail "big-1 did not use the measured rate: $(grep 'job=big-1 submitted' "$TMP/s.log")"
# the work W of the long scene from the fixed-rate limit (to its 60 s rounding),
# then the limit it must get at the measured rate
python3 - "$l0" "$l1" "$rate" << 'PY' || fail "limits: fixed rate $l0 min, measured rate $rate: $l1 min"
import math, sys
l0, l1, rate = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
fixed, margins = 1e3, 2 * 300 + 300
w_lo, w_hi = ((l0 - 1) * 60 - margins) * fixed / 1.5, (l0 * 60 - margins) * fixed / 1.5
lo, hi = math.ceil((1.5 * w_lo / rate + margins) / 60), math.ceil((1.5 * w_hi / rate + margins) / 60)
print("fixed rate: %d min; measured %.4g particle-steps/s: %d min (expected %d..%d)" % (l0, rate, l1, lo, hi))
sys.exit(0 if lo <= l1 <= hi and l1 != l0 else 1)
PY
measured "limits: $l0 min at the fixed rate, $l1 min at the measured $rate particle-steps/s"
stop_daemon s
note ok
