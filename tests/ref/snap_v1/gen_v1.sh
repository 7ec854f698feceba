#!/bin/sh
# Regenerates the version-1 snapshot fixtures beside this script from the core
# of the last commit that wrote format version 1 (the parent of 2e3b416, which
# introduced version 2). Run from the repository root: tests/ref/snap_v1/gen_v1.sh
set -eu
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
git archive 2e3b416^ include libhdp | tar -x -C "$tmp"
for c in "$tmp"/libhdp/*.c; do cc -std=c11 -O2 -I"$tmp/include" -c "$c" -o "$c.o"; done
cc -std=c11 -O2 -I"$tmp/include" "$here/gen_v1.c" "$tmp"/libhdp/*.o -lm -o "$tmp/gen_v1"
"$tmp/gen_v1" "$here"
