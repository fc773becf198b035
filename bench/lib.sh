# lib.sh -- what the table scripts (accuracy.sh, stopping.sh) share; sourced.

# bench_revision ROOT RAW RESUME NAME: the source the numbers come from, taken
# before the tasks run and kept in RAW/REVISION, so that a resumed table names
# the source of its first tasks.  NAME is the bench (accuracy, stopping):
# local changes in core/ or bench/NAME.* are said.
bench_revision() {
    local root=$1 raw=$2 resume=$3 name=$4 rev
    if [ "$resume" = 1 ] && [ -s "$raw/REVISION" ]; then
        cat "$raw/REVISION"
        return
    fi
    rev=$(git -C "$root" rev-parse --short HEAD 2>/dev/null || true)
    if [ -n "$rev" ] && ! git -C "$root" diff --quiet HEAD -- core "bench/$name.c" "bench/$name.sh" 2>/dev/null; then
        rev="$rev + local changes in core/ or bench/$name.*"
    fi
    printf '%s\n' "$rev" > "$raw/REVISION"
    printf '%s\n' "$rev"
}

# bench_machine: "N CPUs of MODEL, OS" for the table's header.
bench_machine() {
    echo "$(getconf _NPROCESSORS_ONLN) CPUs of $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(uname -s)"
}

# bench_build ROOT BUILD TARGET JOBS: configure and build the bench program
# when it is missing.
bench_build() {
    if [ ! -x "$2/bench/$3" ]; then
        cmake -S "$1" -B "$2" -DCMAKE_BUILD_TYPE=Release >/dev/null
        cmake --build "$2" --target "$3" -j "$4" >/dev/null
    fi
}
