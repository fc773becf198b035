#!/usr/bin/env python3
"""check.py [SOURCE_DIR] -- every #include "..." against the table LAYERS.

Reads SOURCE_DIR/LAYERS (the format is explained at its head), lists the
.c, .h, .cu and .inc files git knows in SOURCE_DIR (tracked, or untracked and
not ignored), finds each quoted include as the build does (the including
file's folder, then LAYERS' @path folders in order) and prints
FILE:LINE: a message for every include the table does not allow, every one
it cannot find and every file in no room.  Exit status 0 when there is none,
1 otherwise, 2 when the table itself is bad.
"""
import os
import re
import subprocess
import sys

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def read_table(path):
    rooms, paths, generated = {}, [], set()
    with open(path, encoding="utf-8") as f:
        for n, raw in enumerate(f, 1):
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            if line.startswith("@path "):
                paths = line.split()[1:]
            elif line.startswith("@generated "):
                generated.update(line.split()[1:])
            elif ":" in line:
                room, allowed = line.split(":", 1)
                room = room.strip().rstrip("/")
                if room in rooms:
                    sys.exit("%s:%d: room %s listed twice" % (path, n, room))
                rooms[room] = set(a.rstrip("/") for a in allowed.split() if a != "-")
            else:
                sys.exit("%s:%d: not 'ROOM: ALLOWED...' nor an @ line" % (path, n))
    for room, allowed in rooms.items():
        for a in allowed:
            if a not in rooms and not re.search(r"\.(h|inc)$", a):
                sys.exit("%s: room %s allows %s, which is neither a room nor a header" % (path, room, a))
    return rooms, paths, generated


def room_of(path, rooms):
    best = None
    for r in rooms:
        if path == r or path.startswith(r + "/"):
            if best is None or len(r) > len(best):
                best = r
    return best


def main():
    src = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else ".")
    rooms, paths, generated = read_table(os.path.join(src, "LAYERS"))
    try:
        out = subprocess.run(["git", "-C", src, "ls-files", "-co", "--exclude-standard"], check=True,
                             capture_output=True, text=True).stdout.split("\n")
    except (OSError, subprocess.CalledProcessError):  # not a git checkout: every file but build trees
        out = []
        for d, subdirs, names in os.walk(src):
            subdirs[:] = [s for s in subdirs if not s.startswith((".", "build"))]
            out += [os.path.relpath(os.path.join(d, x), src) for x in names]
    files = sorted(f for f in out if re.search(r"\.(c|h|cu|inc)$", f) and os.path.isfile(os.path.join(src, f)))
    bad = 0
    for f in files:
        room = room_of(f, rooms)
        if room is None:
            print("%s:1: in no room of LAYERS" % f)
            bad += 1
            continue
        with open(os.path.join(src, f), encoding="utf-8", errors="replace") as fh:
            for n, line in enumerate(fh, 1):
                m = INCLUDE.match(line)
                if not m:
                    continue
                inc = m.group(1)
                target = None
                for d in [os.path.dirname(f)] + paths:
                    c = os.path.normpath(os.path.join(d, inc))
                    if os.path.isfile(os.path.join(src, c)) or c in generated:
                        target = c
                        break
                if target is None:
                    print('%s:%d: #include "%s" is not found (the @path folders of LAYERS)' % (f, n, inc))
                    bad += 1
                    continue
                to = room_of(target, rooms)
                if to == room or to in rooms[room] or target in rooms[room]:
                    continue
                print('%s:%d: #include "%s" (%s, room %s): LAYERS does not let %s include it' %
                      (f, n, inc, target, to, room))
                bad += 1
    print("layering: %d files, %d rooms, %d forbidden or unknown includes" % (len(files), len(rooms), bad))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
