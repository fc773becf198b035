#!/bin/sh
# deploy/slurm/campaign.sh -- a campaign on Slurm without the job server: one
# array task per run folder of an expanded campaign, each running
# deploy/slurm/dustdem-job.sh (checkpoint before the time limit, requeue,
# resume), then the report.
#
#   dustdemd campaign expand study.json --out runs/        # runs/<run-id>/scene.json
#   sh deploy/slurm/campaign.sh submit runs/ [SBATCH OPTIONS...] [-- RUN OPTIONS...]
#   sh deploy/slurm/campaign.sh status runs/               # done / failed / waiting, from progress.json
#   sh deploy/slurm/campaign.sh report runs/ report/       # dustdemd campaign report runs/ --out report/
#
# submit: sbatch --array=0-(N-1) over the N runs of DIR/runs.txt (or, without
# it, the folders DIR/*/scene.json in C-locale order: the order the job script
# picks them in) with the script's own
# #SBATCH defaults (--requeue, --signal=B:USR1@300, 1 CPU) and whatever
# options follow (--time=24:00:00 --partition=long --array=...%50 to cap the
# tasks that run at once: an --array given here replaces the computed one).
# Options after -- go to every `dustdemd run` (e.g. -- --checkpoint-every-seconds
# 1800).  It prints the array's job id.  A task whose run has already finished ends
# at once (the run finds its final checkpoint), so submitting the same
# folder again only runs what is left.  DUSTDEMD (environment) is the path of
# dustdemd on the nodes, default the one in PATH here.
#
# The folders must be on a filesystem the nodes share (see dustdem-job.sh).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
LC_ALL=C
export LC_ALL

usage() {
    echo "usage: campaign.sh submit DIR [SBATCH OPTIONS...] [-- RUN OPTIONS...] | status DIR | report DIR OUT" >&2
    exit 2
}

[ $# -ge 2 ] || usage
verb=$1
dir=$2
shift 2
[ -d "$dir" ] || { echo "campaign.sh: $dir is not a folder" >&2; exit 2; }
dir=$(cd "$dir" && pwd)

count_runs() {
    if [ -f "$dir/runs.txt" ]; then
        grep -c . "$dir/runs.txt" || true
        return
    fi
    n=0
    for f in "$dir"/*/scene.json; do
        [ -f "$f" ] && n=$((n + 1))
    done
    echo "$n"
}

case $verb in
submit)
    n=$(count_runs)
    [ "$n" -gt 0 ] || { echo "campaign.sh: no run folders (DIR/<run-id>/scene.json) in $dir" >&2; exit 2; }
    dustdemd=${DUSTDEMD:-$(command -v dustdemd || true)}
    [ -n "$dustdemd" ] || { echo "campaign.sh: dustdemd is not in PATH: set DUSTDEMD=/path/to/dustdemd" >&2; exit 2; }
    case $dustdemd in /*) ;; *) dustdemd=$(pwd)/$dustdemd ;; esac
    # "$@": sbatch options, then optionally -- and the runs' options.  Rebuilt
    # in place (no arrays in sh): the sbatch options, the script and its
    # arguments, the run options; then the originals are shifted away.
    orig=$#
    nsb=0
    for a in "$@"; do
        [ "$a" = -- ] && break
        nsb=$((nsb + 1))
    done
    array="--array=0-$((n - 1))"
    i=0
    for a in "$@"; do
        i=$((i + 1))
        if [ $i -le $nsb ]; then
            case $a in --array=* | -a*) array="" ;; esac
            set -- "$@" "$a"
        fi
    done
    set -- "$@" "$here/dustdem-job.sh" "$dustdemd" "$dir"
    i=0
    for a in "$@"; do
        i=$((i + 1))
        [ $i -gt $((nsb + 1)) ] && [ $i -le "$orig" ] && set -- "$@" "$a"
    done
    shift "$orig"
    # shellcheck disable=SC2086
    exec sbatch --parsable $array --job-name=dustdem-campaign "$@"
    ;;
status)
    done=0 failed=0 other=0
    for f in "$dir"/*/scene.json; do
        [ -f "$f" ] || continue
        run=${f%/scene.json}
        state=$(sed -n 's/^[[:space:]]*"state":[[:space:]]*"\([a-z]*\)".*/\1/p' "$run/progress.json" 2> /dev/null)
        if [ -f "$run/result.json" ]; then
            done=$((done + 1))
        elif [ "$state" = failed ]; then
            failed=$((failed + 1))
            echo "failed: ${run##*/}: $(sed -n 's/^[[:space:]]*"message":[[:space:]]*"\(.*\)",$/\1/p' "$run/progress.json")"
        else
            other=$((other + 1))
        fi
    done
    echo "$done done, $failed failed, $other not finished (of $((done + failed + other)))"
    ;;
report)
    [ $# -eq 1 ] || usage
    dustdemd=${DUSTDEMD:-dustdemd}
    exec "$dustdemd" campaign report "$dir" --out "$1"
    ;;
*) usage ;;
esac
