# fake.sh -- sourced after lib.sh: squeue, scontrol and scancel in $FAKE, in
# front of the real ones on PATH (the executor runs them by name), that change
# what the server is told, as files in $FAKE say.  Any call but the server's
# own listing (squeue --format=%A|%T|%B|%k|%r) and `scontrol show job ID`
# goes to the real command unchanged (the job script, the tests' own looks).
#   $FAKE/blank     present: the server's squeue listing is empty (exit 0);
#                   every such listing adds a line to $FAKE/blank.n
#   $FAKE/foreign   Slurm job ids, one a line, that the server sees with
#                   another job's comment (in squeue and scontrol): the ids
#                   Slurm has given to other jobs
#   $FAKE/scancel.log  every scancel's arguments, a line each
#   $FAKE/squeue.n  a line for every listing of the server
# fake_listings N: waits until the server has taken N more listings.
FAKE=$TMP/fake
mkdir -p "$FAKE"
real_squeue=$(command -v squeue) || fail "no squeue"
real_scontrol=$(command -v scontrol) || fail "no scontrol"
real_scancel=$(command -v scancel) || fail "no scancel"

cat > "$FAKE/squeue" << S
#!/bin/sh
mine=0
for a in "\$@"; do [ "\$a" = '--format=%A|%T|%B|%k|%r' ] && mine=1; done
[ \$mine = 1 ] || exec '$real_squeue' "\$@"
echo x >> '$FAKE/squeue.n'
if [ -f '$FAKE/blank' ]; then
    echo x >> '$FAKE/blank.n'
    exit 0
fi
out=\$('$real_squeue' "\$@") || exit \$?
printf '%s\n' "\$out" | awk -F'|' -v OFS='|' 'NR == FNR { f[\$1] = 1; next } (\$1 in f) { \$4 = "someone else'"'"'s job" } { print }' '$FAKE/foreign' -
S
cat > "$FAKE/scontrol" << S
#!/bin/sh
if [ "\$1" = show ] && [ "\$2" = job ] && [ \$# -eq 3 ] && [ -f '$FAKE/foreign' ] && grep -qx "\$3" '$FAKE/foreign'; then
    out=\$('$real_scontrol' "\$@") || { rc=\$?; printf '%s\n' "\$out"; exit \$rc; }
    printf '%s\n' "\$out" | sed 's/^\([[:space:]]*\)Comment=.*/\1Comment=someone else'"'"'s job /'
    exit 0
fi
exec '$real_scontrol' "\$@"
S
cat > "$FAKE/scancel" << S
#!/bin/sh
echo "\$*" >> '$FAKE/scancel.log'
exec '$real_scancel' "\$@"
S
chmod +x "$FAKE/squeue" "$FAKE/scontrol" "$FAKE/scancel"
echo - > "$FAKE/foreign" # never empty: awk reads it as the first file
: > "$FAKE/scancel.log"
PATH=$FAKE:$PATH
export PATH

fake_count() {
    [ -f "$FAKE/$1" ] && wc -l < "$FAKE/$1" || echo 0
}

fake_listings() {
    _want=$(($(fake_count squeue.n) + $1))
    _enough() { [ "$(fake_count squeue.n)" -ge "$_want" ]; }
    wait_until "$1 more listings of the server" 120 _enough
}
