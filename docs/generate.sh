#!/bin/sh
# docs/generate.sh -- regenerate the parts of docs/ that the code prints, so that
# no number or key list in them is copied by hand:
#   docs/scene.md      the scene keys (dustdemd run --help: proto/scene.c's field table)
#   docs/materials.md  the material presets and their derived pair constants (dustdemd materials)
# Each generated part sits between a "BEGIN generated" and an "END generated" line.
#
#   sh docs/generate.sh [DUSTDEMD]           rewrite the files (default ./build/daemon/dustdemd)
#   sh docs/generate.sh --check [DUSTDEMD]   exit 1 if a file is not current (ctest docs_current)
set -eu
check=0
if [ "${1:-}" = "--check" ]; then
    check=1
    shift
fi
here=$(cd "$(dirname "$0")" && pwd)
dustdemd=${1:-$here/../build/daemon/dustdemd}
[ -x "$dustdemd" ] || { echo "docs/generate.sh: $dustdemd is not executable (build first)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# replace FILE NAME CONTENT_FILE: the lines between "<!-- BEGIN generated: NAME" and "<!-- END generated"
replace() {
    awk -v name="$2" -v content="$3" '
        index($0, "<!-- BEGIN generated: " name) == 1 { print; while ((getline line < content) > 0) print line; skip = 1; next }
        skip && index($0, "<!-- END generated") == 1 { skip = 0 }
        !skip { print }' "$1" > "$tmp/out"
    if [ "$check" = 1 ]; then
        cmp -s "$1" "$tmp/out" || { echo "$1 is not current: run sh docs/generate.sh" >&2; diff "$1" "$tmp/out" >&2 || true; exit 1; }
    else
        cp "$tmp/out" "$1"
    fi
}

{ echo '```'; "$dustdemd" run --help | sed -n '/^scene keys/,$p'; echo '```'; } > "$tmp/keys"
replace "$here/scene.md" "scene keys" "$tmp/keys"
"$dustdemd" materials > "$tmp/materials"
replace "$here/materials.md" "materials" "$tmp/materials"
