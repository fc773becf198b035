#!/bin/sh
# dustdem-job.sh -- one dustdem run as a Slurm batch job that outlives its
# wall-time limit: it runs `dustdemd run --resume-or-start` in the run's
# folder, checkpoints when Slurm warns that the limit is near, and requeues
# itself, so that a run of weeks goes on through any number of windows.
#
# The job server (`dustdemd serve --executor slurm`) submits this very text
# (compiled into dustdemd) for each job; without a server, submit it as an
# array over the folders of an expanded campaign:
#
#   dustdemd campaign expand study.json --out runs/      # runs/<run-id>/scene.json
#   n=$(ls -d runs/*/scene.json | wc -l)
#   sbatch --array=0-$((n - 1))%50 --time=24:00:00 --partition=PART \
#       deploy/slurm/dustdem-job.sh "$(command -v dustdemd)" runs/
#   # ... when every task has ended:
#   dustdemd campaign report runs/ --out report/
#   (deploy/slurm/campaign.sh wraps these: submit, status, report)
#
# usage: sbatch [sbatch options] dustdem-job.sh DUSTDEMD DIR [RUN OPTIONS...]
#   DUSTDEMD  absolute path of dustdemd on the nodes
#   DIR       a run folder holding scene.json, or (in an array job) a folder
#             of run folders DIR/<run-id>/scene.json: task i takes the run on
#             line i + 1 of DIR/runs.txt (written by `dustdemd campaign
#             expand`), or without that file the i-th folder in C-locale order
#   RUN OPTIONS  passed to `dustdemd run` after the script's own (e.g.
#             --checkpoint-every-seconds 1800); nothing here is evaluated
#
# Every folder must be on a filesystem the nodes share, at the same path,
# with working flock (NFS, Lustre with -o flock, GPFS, BeeGFS, CephFS).
#
# What happens when (exit statuses of dustdemd: daemon/exit_status.h):
#   run exits 0 (done: result.json)         the job ends COMPLETED
#   Slurm's USR1 before the limit           the run checkpoints and exits 4;
#     (--signal=B:USR1@SECONDS) or the      the job requeues itself
#     run's own --max-wall-seconds (set     (scontrol requeue) and runs again
#     from the time left, 120 s early)      from that checkpoint
#   run exits 5 (another copy of this job   requeued: tried again later
#     still holds the folder)
#   SIGTERM (scancel, node failure,         the run checkpoints, exits 4; the
#     preemption, the limit itself)         job ends as Slurm decides (a node
#                                           failure requeues it: --requeue)
#   run exits 1, 2 or 3 (system error, bad  the job ends FAILED with that exit
#     input, simulation failed)             code; never requeued; the reason is
#                                           in DIR/progress.json and slurm.out
# A copy that finds it is no longer the job's current incarnation (Slurm
# requeued the job while this copy ran on: a node it thought dead) never
# requeues it, nor does a window that made no progress (the signal margin
# must be well below --time).  Output: appended to DIR/slurm.out.
#SBATCH --job-name=dustdem
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --signal=B:USR1@300
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
set -u
LC_ALL=C
export LC_ALL

say() {
    echo "dustdem-job: $*"
}

[ $# -ge 2 ] || {
    echo "usage: sbatch [options] dustdem-job.sh DUSTDEMD DIR [RUN OPTIONS...]" >&2
    exit 2
}
dustdemd=$1
dir=$2
shift 2
case $dustdemd in
/*) ;;
*) dustdemd=$(pwd)/$dustdemd ;; # relative to where the job starts (--chdir)
esac

if [ -n "${SLURM_ARRAY_TASK_ID:-}" ] && [ ! -f "$dir/scene.json" ] && [ -f "$dir/runs.txt" ]; then
    id=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" "$dir/runs.txt")
    case $id in
    '' | */* | .*)
        echo "dustdem-job: array task $SLURM_ARRAY_TASK_ID: no run on line $((SLURM_ARRAY_TASK_ID + 1)) of $dir/runs.txt" >&2
        exit 2
        ;;
    esac
    dir=$dir/$id
elif [ -n "${SLURM_ARRAY_TASK_ID:-}" ] && [ ! -f "$dir/scene.json" ]; then
    i=0
    run=""
    for f in "$dir"/*/scene.json; do
        [ -f "$f" ] || continue
        if [ "$i" -eq "$SLURM_ARRAY_TASK_ID" ]; then
            run=${f%/scene.json}
            break
        fi
        i=$((i + 1))
    done
    [ -n "$run" ] || {
        echo "dustdem-job: array task $SLURM_ARRAY_TASK_ID: $dir has only $i run folders (DIR/<run-id>/scene.json)" >&2
        exit 2
    }
    dir=$run
fi
cd "$dir" 2> /dev/null || {
    echo "dustdem-job: cannot enter $dir on $(hostname): run folders must be on a filesystem the nodes share" >&2
    exit 2
}
exec >> slurm.out 2>&1
[ -f scene.json ] || {
    say "no scene.json in $(pwd) on $(hostname): run folders must be on a filesystem the nodes share"
    exit 2
}
[ -x "$dustdemd" ] || {
    say "$dustdemd is not an executable on $(hostname) (the path of dustdemd on the nodes)"
    exit 2
}
incarnation=${SLURM_RESTART_COUNT:-0}
# this job for scontrol and squeue: an array task by ARRAYID_TASKID (its own
# SLURM_JOB_ID may also be the id of the whole array)
self=${SLURM_JOB_ID:-0}
[ -n "${SLURM_ARRAY_TASK_ID:-}" ] && self=${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}
say "Slurm job $self (restart $incarnation) on $(hostname) at $(date '+%Y-%m-%d %H:%M:%S') in $(pwd)"

# decimal without leading zeros ("08" -> 8)
dec() {
    echo "$1" | sed 's/^0*//; s/^$/0/'
}

# Seconds left before this job's time limit, or nothing (no limit, unknown).
time_left() {
    left=$(squeue -h -j "$self" -o %L 2> /dev/null | head -n 1)
    case $left in
    '' | *[!0-9:-]*) return 0 ;;
    esac
    days=0
    case $left in
    *-*)
        days=$(dec "${left%%-*}")
        left=${left#*-}
        ;;
    esac
    IFS=: read -r a b c << EOF
$left
EOF
    if [ -n "${c:-}" ]; then
        s=$(($(dec "$a") * 3600 + $(dec "$b") * 60 + $(dec "$c")))
    elif [ -n "${b:-}" ]; then
        s=$(($(dec "$a") * 60 + $(dec "$b")))
    else
        s=$(dec "$a")
    fi
    echo $((days * 86400 + s))
}

# The run stops by itself 120 s before the limit (a fifth of the time left
# for short windows), in case the USR1 never comes.
maxwall=""
left=$(time_left)
if [ -n "$left" ]; then
    if [ "$left" -gt 600 ]; then maxwall=$((left - 120)); else maxwall=$((left * 4 / 5)); fi
fi

got=""
pid=""
trap 'got=USR1; [ -n "$pid" ] && kill -USR1 "$pid" 2> /dev/null' USR1
trap 'got=TERM; [ -n "$pid" ] && kill -TERM "$pid" 2> /dev/null' TERM INT
"$dustdemd" run scene.json --out "$(pwd)" --resume-or-start --wait-lock 120 --quiet \
    --threads "${SLURM_CPUS_PER_TASK:-1}" ${maxwall:+--max-wall-seconds "$maxwall"} "$@" &
pid=$!
# wait returns early when a trapped signal arrives; wait again until the
# run itself has ended
rc=0
wait "$pid" || rc=$?
while kill -0 "$pid" 2> /dev/null; do
    rc=0
    wait "$pid" || rc=$?
done

case $rc in
0)
    say "done (result.json)"
    exit 0
    ;;
4 | 5)
    if [ "$got" = TERM ]; then
        say "stopped by SIGTERM after a checkpoint (exit $rc); Slurm decides what follows"
        exit "$rc"
    fi
    now=$(scontrol show job -o "$self" 2> /dev/null | grep "^JobId=${SLURM_JOB_ID:-0} " | tr ' ' '\n' |
        sed -n 's/^Restarts=//p')
    if [ "$now" != "$incarnation" ]; then
        say "exit $rc, but this copy is restart $incarnation and the job is at restart ${now:-unknown}: not requeued"
        exit "$rc"
    fi
    if [ "$rc" -eq 4 ]; then
        # a window that made no progress would requeue forever (a --signal
        # margin as long as --time sends USR1 at once): stop there
        step=$(sed -n 's/^[[:space:]]*"step":[[:space:]]*\([0-9]*\),$/\1/p' progress.json 2> /dev/null)
        from=$(sed -n 's/^[[:space:]]*"resumed_step":[[:space:]]*\([0-9]*\),$/\1/p' progress.json 2> /dev/null)
        if [ -n "$step" ] && [ "$step" -le "${from:-0}" ]; then
            say "stopped at step $step, where this window began: no progress, not requeued (is the --signal margin as long as --time?)"
            exit "$rc"
        fi
        why="checkpointed (${got:-max-wall-seconds})"
    else
        why="the folder is held by another copy"
    fi
    say "$why: requeueing job $self"
    if scontrol requeue "$self"; then
        exit 0
    fi
    say "scontrol requeue failed: continue with sbatch again (the run resumes from its checkpoint)"
    exit "$rc"
    ;;
*)
    say "dustdemd run failed (exit $rc): see progress.json and the lines above; not requeued"
    exit "$rc"
    ;;
esac
